//! Write an FMU's `modelDescription.xml` and `resources/case.toml` for a preset:
//! `softswitch-fmu-description PRESET DIR` (what `crates/fmu/build.sh` runs). The variables come
//! from the core's key table, the start values from the preset.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [preset, dir] = args.as_slice() else {
        eprintln!("usage: softswitch-fmu-description PRESET DIR");
        return ExitCode::from(2);
    };
    let preset_path = PathBuf::from(preset);
    let loaded = match softswitch_core::preset::load(&preset_path) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let dir = PathBuf::from(dir);
    let (xml, guid) = softswitch_fmu::variables::model_description(&loaded.case);
    let header = format!(
        "Start values of the softswitch FMU: preset {} ({}), every key in its unit.\nGUID {guid}",
        loaded.name,
        preset_path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default()
    );
    let case_toml = softswitch_core::preset::to_toml(&loaded.case, &header);
    let write = |p: PathBuf, text: &str| -> Result<(), String> {
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        std::fs::write(&p, text).map_err(|e| format!("cannot write {}: {e}", p.display()))
    };
    // fmi2Instantiate recomputes the GUID from the case it reads back: check it gets this one
    let done = write(dir.join("modelDescription.xml"), &xml)
        .and_then(|_| write(dir.join("resources/case.toml"), &case_toml))
        .and_then(|_| softswitch_fmu::resource_case(&dir.join("resources")))
        .and_then(|back| match softswitch_fmu::variables::model_description(&back).1 {
            g if g == guid => Ok(()),
            g => Err(format!("resources/case.toml reads back as GUID {g}, not {guid}: the FMU would refuse it")),
        });
    match done {
        Ok(()) => {
            println!("{guid}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
