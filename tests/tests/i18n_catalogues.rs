//! The interface's string catalogues (`frontend/i18n/<lang>.json`): every key of English
//! exists in every language, with the same `{placeholders}`, and no text is empty. Read from the
//! files themselves, because the front-end crate's own tests do not run on the host.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use taratura_tests::workspace_root;

/// language code → (key → text), one file each.
type Catalogues = BTreeMap<String, BTreeMap<String, String>>;

fn catalogue_dir() -> PathBuf {
    workspace_root().join("frontend").join("i18n")
}

fn read_catalogues(dir: &Path) -> Catalogues {
    let mut languages = Catalogues::new();
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("a folder entry").path();
        assert_eq!(
            path.extension().and_then(|e| e.to_str()),
            Some("json"),
            "{}: only <lang>.json files belong in frontend/i18n",
            path.display()
        );
        let lang = path
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("a UTF-8 file name")
            .to_string();
        let text = std::fs::read_to_string(&path).expect("readable");
        let entries: BTreeMap<String, String> = serde_json::from_str(&text).unwrap_or_else(|e| {
            panic!(
                "{} is not a flat JSON object of strings: {e}",
                path.display()
            )
        });
        languages.insert(lang, entries);
    }
    languages
}

fn placeholders(text: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let mut rest = text;
    while let Some(start) = rest.find('{') {
        let after = &rest[start + 1..];
        let Some(end) = after.find('}') else { break };
        found.insert(after[..end].to_string());
        rest = &after[end + 1..];
    }
    found
}

#[test]
fn every_key_of_english_exists_in_every_language_with_the_same_placeholders() {
    let all = read_catalogues(&catalogue_dir());
    let english = all.get("en").expect("frontend/i18n/en.json");
    assert!(english.len() > 100, "only {} English texts", english.len());
    assert!(all.len() >= 2, "only {} language(s)", all.len());
    let mut problems = Vec::new();
    for (lang, translated) in &all {
        for (key, text) in english {
            match translated.get(key) {
                None => problems.push(format!("{lang}.json lacks {key}")),
                Some(t) if t.trim().is_empty() => {
                    problems.push(format!("{lang}.json: {key} is empty"));
                }
                Some(t) if placeholders(t) != placeholders(text) => problems.push(format!(
                    "{lang}.json: {key} has placeholders {:?}, English has {:?}",
                    placeholders(t),
                    placeholders(text)
                )),
                Some(_) => {}
            }
        }
        for key in translated.keys().filter(|k| !english.contains_key(*k)) {
            problems.push(format!("{lang}.json has {key}, which English lacks"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn placeholders_are_found() {
    assert_eq!(
        placeholders("Line {line}: {key} twice"),
        BTreeSet::from(["line".to_string(), "key".to_string()])
    );
    assert!(placeholders("none").is_empty());
}

/// The app fetches `/i18n/<code>.json` for each code its `Lang` knows
/// (`frontend/src/i18n.rs`): a file without a language would never reach a page, and a
/// language without a file would be a failed request in every browser that picks it.
#[test]
fn every_language_of_the_app_has_a_catalogue_and_every_catalogue_a_language() {
    let source = std::fs::read_to_string(workspace_root().join("frontend/src/i18n.rs"))
        .expect("frontend/src/i18n.rs");
    let code_fn = source
        .split_once("pub fn code(self) -> &'static str {")
        .and_then(|(_, rest)| rest.split_once("pub fn name"))
        .map(|(body, _)| body)
        .expect("Lang::code in frontend/src/i18n.rs");
    let codes: BTreeSet<String> = code_fn
        .split("=> \"")
        .skip(1)
        .filter_map(|rest| rest.split_once('"').map(|(code, _)| code.to_string()))
        .collect();
    let files: BTreeSet<String> = read_catalogues(&catalogue_dir()).into_keys().collect();
    assert!(
        codes.contains("en") && codes.contains("it"),
        "codes {codes:?}"
    );
    assert_eq!(codes, files, "Lang's codes against frontend/i18n/*.json");
}
