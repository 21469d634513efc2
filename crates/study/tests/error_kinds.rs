//! The public entry points return `StudyError`, whose `kind()` is what a front end maps (the
//! command line's exit code, the Python package's exception class): bad input is `BadInput`, a
//! run the caller stopped is `Interrupted`, and the message is the whole chain of causes.

use softswitch_study::{ErrorKind, NoFront, robust, runner::Interrupted};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn bad_input_is_bad_input() {
    let preset = root().join("presets/baseline.toml");
    let e = softswitch_study::load_case(&preset, &["no_such_key=1".into()]).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::BadInput, "{e}");
    assert!(e.to_string().contains("no_such_key"), "{e}");

    let missing = root().join("presets/no-such-preset.toml");
    let e = softswitch_study::load_case(&missing, &[]).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::BadInput, "{e}");

    // a flag's bad value, refused before anything runs
    let args = robust::Args { preset: root().join("tests/robust-tiny.toml"), draws: Some(0), ..Default::default() };
    let e = robust::load(&args).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::BadInput, "{e}");
    assert!(e.to_string().starts_with("--draws 0"), "{e}");
}

#[test]
fn a_stopped_run_is_interrupted() {
    let out = std::env::temp_dir().join(format!("softswitch-error-kinds-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let args = robust::Args {
        preset: root().join("tests/robust-tiny.toml"),
        draws: Some(1),
        out: Some(out.clone()),
        threads: Some(1),
        quiet: true,
        ..Default::default()
    };
    let e = robust::run_until(&args, &|| true, &NoFront).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Interrupted, "{e}");
    let i = e.downcast_ref::<Interrupted>().expect("the Interrupted cause");
    assert_eq!((i.finished, i.out.as_path()), (0, out.as_path()));
    std::fs::remove_dir_all(&out).unwrap();
}
