//! Black-box tests of `taratura def show` and `taratura def write` (the real binary).

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;
use taratura_shared::coefficients::def::SEED_EXAMPLE_DEF;
use taratura_shared::coefficients::{CoefficientKey, Coefficients};

fn taratura(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(args)
        .output()
        .expect("run the taratura binary")
}

fn write_file(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write temp file");
    path.to_str().expect("UTF-8 temp path").to_string()
}

fn stdout(output: &Output) -> String {
    String::from_utf8(output.stdout.clone()).expect("UTF-8 stdout")
}

fn stderr(output: &Output) -> String {
    String::from_utf8(output.stderr.clone()).expect("UTF-8 stderr")
}

#[test]
fn show_prints_the_20_coefficients_of_the_seed_def() {
    let dir = tempfile::tempdir().expect("temp dir");
    let def = write_file(dir.path(), "seed.def", SEED_EXAMPLE_DEF);
    let output = taratura(&["def", "show", &def]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json: Value = serde_json::from_str(&stdout(&output)).expect("JSON on stdout");
    let object = json.as_object().expect("one object");
    assert_eq!(object.len(), 20);
    let seed = Coefficients::seed_example();
    for key in CoefficientKey::ALL {
        assert_eq!(
            object[key.def_name()].as_f64(),
            Some(seed.get(key)),
            "{key}"
        );
    }
    // The report prints K1z as -2.14964461326599: the instrument's float32.
    assert_eq!(object["K1z"].as_f64(), Some(f64::from(-2.149_644_6_f32)));
}

#[test]
fn write_prints_the_canonical_def_and_show_reads_it_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    let def = write_file(dir.path(), "seed.def", SEED_EXAMPLE_DEF);
    let shown = stdout(&taratura(&["def", "show", &def]));
    let json = write_file(dir.path(), "seed.json", &shown);

    let output = taratura(&["def", "write", &json]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    let lines: Vec<&str> = text.split_terminator("\r\n").collect();
    assert_eq!(lines.len(), 20);
    assert_eq!(lines[9], "K1x= 2.11668395996094E+0000");
    assert_eq!(lines[13], "K2y=-9.61365149123594E-0005");
    assert_eq!(lines[19], "KVBAT= 1.23275101184845E+0000");

    let rewritten = write_file(dir.path(), "rewritten.def", &text);
    let again = stdout(&taratura(&["def", "show", &rewritten]));
    assert_eq!(again, shown);
}

#[test]
fn write_refuses_missing_and_unknown_keys() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut object = serde_json::to_value(Coefficients::seed_example()).expect("JSON");
    let map = object.as_object_mut().expect("object");
    map.remove("KTF0");
    map.insert("Xi".into(), Value::from(0.0));
    let json = write_file(dir.path(), "bad.json", &object.to_string());
    let output = taratura(&["def", "write", &json]);
    assert!(!output.status.success());
    assert!(output.stdout.is_empty());
    let message = stderr(&output);
    assert_eq!(message.lines().count(), 1, "{message}");
    assert!(message.contains("missing key(s) KTF0"), "{message}");
    assert!(message.contains("unknown key(s) Xi"), "{message}");
}

#[test]
fn show_names_line_and_key_of_a_broken_def() {
    let dir = tempfile::tempdir().expect("temp dir");
    let duplicate = format!("{SEED_EXAMPLE_DEF}K1x=2.1\n");
    let cases = [
        (
            duplicate,
            "line 12: duplicate key K1x (first given on line 1)",
        ),
        (
            SEED_EXAMPLE_DEF.replace("KTE= 7.51599948853254E-0003", "KTE= seven"),
            "line 8: value of KTE is not a finite number: \"seven\"",
        ),
        (
            SEED_EXAMPLE_DEF
                .lines()
                .take(10)
                .collect::<Vec<_>>()
                .join("\n"),
            "missing key KVBAT: the file ends at line 10",
        ),
    ];
    for (index, (text, expected)) in cases.into_iter().enumerate() {
        let def = write_file(dir.path(), &format!("broken{index}.def"), &text);
        let output = taratura(&["def", "show", &def]);
        assert!(!output.status.success(), "{expected}");
        let message = stderr(&output);
        assert_eq!(message.lines().count(), 1, "{message}");
        assert!(message.contains(expected), "{message}");
        assert!(message.contains(&def), "names the file: {message}");
    }
}

#[test]
fn a_missing_file_is_named() {
    let output = taratura(&["def", "show", "/nonexistent/coefficients.def"]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("/nonexistent/coefficients.def"));
}
