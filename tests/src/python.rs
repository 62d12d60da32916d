//! The tests' Python (MagPy and cdflib, from `scripts/magpy-env`) as a second and third
//! reader of the files the product writes and reads: a script run on files, its last line of
//! stdout read as JSON.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::magpy::magpy_python;

/// The Python with MagPy and cdflib, or `None` with a note (a failure under `CI=true`, where no
/// such test may skip).
pub fn magpy_and_cdflib() -> Option<PathBuf> {
    let python = magpy_python()?;
    let works = Command::new(&python)
        .args(["-c", "import cdflib"])
        .output()
        .is_ok_and(|o| o.status.success());
    if works {
        return Some(python);
    }
    let message = format!(
        "{} has MagPy but not cdflib (run scripts/magpy-env)",
        python.display()
    );
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{message} (CI=true)");
    }
    eprintln!("note: {message}; cdflib test not run");
    None
}

/// Runs `script` with `args` and returns the JSON of its last line of output.
pub fn run_json(python: &Path, script: &str, args: &[&Path]) -> serde_json::Value {
    let output = Command::new(python)
        .args(["-c", script])
        .args(args)
        .output()
        .expect("python runs");
    assert!(
        output.status.success(),
        "the Python script failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    let line = stdout
        .lines()
        .last()
        .expect("the script printed its result");
    serde_json::from_str(line).expect("JSON from the script")
}
