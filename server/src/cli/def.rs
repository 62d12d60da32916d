//! `taratura def show FILE` and `taratura def write FILE.json`: the vendor `.def` coefficient
//! file to JSON and back.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use serde_json::{Map, Value};
use taratura_shared::coefficients::{CoefficientKey, Coefficients, parse_def, write_def};

#[derive(Debug, Args)]
pub struct DefArgs {
    #[command(subcommand)]
    pub command: DefCommand,
}

#[derive(Debug, Subcommand)]
pub enum DefCommand {
    /// Print the 20 coefficients of a vendor .def file as one JSON object keyed by .def name.
    Show {
        /// The .def file.
        file: PathBuf,
    },
    /// Print the canonical .def text (CRLF lines) of a JSON object holding the 20 coefficients.
    Write {
        /// A JSON file with one object: the 20 .def names as keys, numbers as values.
        file: PathBuf,
    },
}

pub fn run(args: DefArgs) -> anyhow::Result<()> {
    match args.command {
        DefCommand::Show { file } => {
            let text = read_text(&file)?;
            let json = show_json(&text).with_context(|| file.display().to_string())?;
            println!("{json}");
        }
        DefCommand::Write { file } => {
            let text = read_text(&file)?;
            let def = def_from_json(&text).with_context(|| file.display().to_string())?;
            print!("{def}");
        }
    }
    Ok(())
}

fn read_text(file: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(file).with_context(|| format!("reading {}", file.display()))?;
    // A non-ASCII byte can only be in a key or value, which the parser then names.
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The JSON object of a `.def` text, one line: the 20 `.def` names in block order.
pub fn show_json(def_text: &str) -> anyhow::Result<String> {
    let coefficients = parse_def(def_text)?;
    // Serialised from the struct (not a `Value`) so the keys keep the block order.
    Ok(serde_json::to_string(&coefficients)?)
}

/// The canonical `.def` text of a JSON object with exactly the 20 `.def` names as keys.
pub fn def_from_json(json_text: &str) -> anyhow::Result<String> {
    let json: Value = serde_json::from_str(json_text).context("not valid JSON")?;
    let Some(object) = json.as_object() else {
        bail!("expected a JSON object with the 20 .def keys");
    };
    let coefficients = coefficients_from_object(object)?;
    Ok(write_def(&coefficients)?)
}

fn coefficients_from_object(object: &Map<String, Value>) -> anyhow::Result<Coefficients> {
    let missing: Vec<&str> = CoefficientKey::ALL
        .iter()
        .map(|key| key.def_name())
        .filter(|name| !object.contains_key(*name))
        .collect();
    let unknown: Vec<&str> = object
        .keys()
        .map(String::as_str)
        .filter(|name| CoefficientKey::from_def_name(name).is_none())
        .collect();
    let mut problems = Vec::new();
    if !missing.is_empty() {
        problems.push(format!("missing key(s) {}", missing.join(", ")));
    }
    if !unknown.is_empty() {
        problems.push(format!("unknown key(s) {}", unknown.join(", ")));
    }
    if !problems.is_empty() {
        bail!("{}", problems.join("; "));
    }
    let mut coefficients = Coefficients::zero();
    for key in CoefficientKey::ALL {
        let value = &object[key.def_name()];
        let number = value
            .as_f64()
            .with_context(|| format!("{key} is not a number: {value}"))?;
        coefficients.set(key, number);
    }
    Ok(coefficients)
}

#[cfg(test)]
mod tests {
    use taratura_shared::coefficients::def::SEED_EXAMPLE_DEF;

    use super::*;

    fn show_value(text: &str) -> Value {
        serde_json::from_str(&show_json(text).expect("valid .def")).expect("JSON")
    }

    #[test]
    fn show_gives_the_20_keys_in_block_order() {
        let json = show_json(SEED_EXAMPLE_DEF).expect("seed");
        let positions: Vec<usize> = CoefficientKey::ALL
            .iter()
            .map(|key| {
                json.find(&format!("\"{}\":", key.def_name()))
                    .unwrap_or_else(|| panic!("{key} in {json}"))
            })
            .collect();
        assert!(positions.windows(2).all(|w| w[0] < w[1]), "{json}");
        let object = show_value(SEED_EXAMPLE_DEF);
        assert_eq!(object.as_object().map(Map::len), Some(20));
        // The float32 nearest to the report's 2.11668395996094.
        assert_eq!(object["K1x"].as_f64(), Some(2.116_683_959_960_937_5));
        assert_eq!(object["KTE0"].as_f64(), Some(-237.0));
    }

    #[test]
    fn write_is_the_canonical_def_of_the_json() {
        let json = show_json(SEED_EXAMPLE_DEF).expect("seed");
        let def = def_from_json(&json).expect("20 keys");
        assert_eq!(
            def,
            write_def(&Coefficients::seed_example()).expect("finite")
        );
        assert!(def.starts_with("Ax1= 0.00000000000000E+0000\r\nAy1="));
    }

    #[test]
    fn write_names_missing_and_unknown_keys() {
        let mut json = show_value(SEED_EXAMPLE_DEF);
        let object = json.as_object_mut().expect("object");
        object.remove("K2y");
        object.remove("KVBAT");
        object.insert("Beta".into(), Value::from(0.0));
        let err = def_from_json(&json.to_string()).expect_err("bad keys");
        assert_eq!(
            err.to_string(),
            "missing key(s) K2y, KVBAT; unknown key(s) Beta"
        );
    }

    #[test]
    fn write_names_a_value_that_is_not_a_number() {
        let mut json = show_value(SEED_EXAMPLE_DEF);
        json["KTF"] = Value::from("7.5e-3");
        let err = def_from_json(&json.to_string()).expect_err("string value");
        assert_eq!(err.to_string(), "KTF is not a number: \"7.5e-3\"");
        let err = def_from_json("[1, 2]").expect_err("array");
        assert!(err.to_string().contains("JSON object"), "{err}");
    }
}
