//! Plot helpers shared by every command: fonts bundled in a crate, so plots render on a machine
//! with no fonts installed.

use std::sync::Once;

static FONTS: Once = Once::new();

/// Register the bundled DejaVu fonts with plotters (once per process).
pub fn init_fonts() {
    FONTS.call_once(|| {
        use plotters::style::{FontStyle, register_font};
        let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
        let _ = register_font("sans-serif", FontStyle::Italic, dejavu::sans::oblique());
    });
}
