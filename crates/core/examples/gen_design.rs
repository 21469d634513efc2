// Prints the design preset with each key's description (used once to write presets/design.toml).
use softswitch_core::Case;
use softswitch_core::params::{Group, Kind, PARAM_SPECS};
fn main() {
    let case = Case::default();
    let groups = [
        (Group::Operating, "Operating point"),
        (Group::Valve, "3-way valve and load line"),
        (Group::Fluid, "Oil, air and volumes"),
        (Group::Piston, "Soft switch piston, spring and sleeve"),
        (Group::CheckValve, "Check valves behind the piston"),
        (Group::Numerics, "Numerical guards (ours, see model-notes)"),
        (Group::Run, "Run settings"),
    ];
    println!("circuit = \"soft-switch\"");
    for (g, title) in groups {
        println!("\n# --- {title}");
        for s in PARAM_SPECS.iter().filter(|s| s.group == g) {
            let v = (s.get)(&case);
            let val = match s.kind {
                Kind::Bool => format!("{}", v != 0.0),
                Kind::Integer => format!("{}", v as i64),
                Kind::Real => {
                    let x = v / s.scale;
                    let r = (x * 1e9).round() / 1e9;
                    format!("{r:?}")
                }
            };
            println!("{} = {}{}# {}", s.key, val, " ".repeat(8usize.saturating_sub(val.len()) + 1), s.doc);
        }
    }
}
