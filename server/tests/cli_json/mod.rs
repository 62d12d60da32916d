//! Running the real `taratura` binary for a subcommand that prints one JSON document.

use std::process::Command;

use serde_json::Value;

/// Exit success, the JSON on stdout (`Null` on failure), and stderr.
pub fn taratura(args: &[&str]) -> (bool, Value, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(args)
        .output()
        .expect("the binary runs");
    let stderr = String::from_utf8(out.stderr).expect("utf-8 stderr");
    let stdout = String::from_utf8(out.stdout).expect("utf-8 stdout");
    let json = if out.status.success() {
        serde_json::from_str(&stdout).expect("stdout is one JSON document")
    } else {
        Value::Null
    };
    (out.status.success(), json, stderr)
}

/// `v[key]` as a number, or a failure naming the key.
pub fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}
