//! The interface's string catalogues (`frontend/i18n/<lang>/<page>.json`): every key of English
//! exists in every language, with the same `{placeholders}`, and no text is empty. Read from the
//! files themselves, because the front-end crate's own tests do not run on the host.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use taratura_tests::workspace_root;

type Catalogue = BTreeMap<String, BTreeMap<String, String>>;

/// page name → (key → text) of one language's folder.
fn read_language(dir: &Path) -> Catalogue {
    let mut pages = Catalogue::new();
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("a folder entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let page = path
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
        pages.insert(page, entries);
    }
    pages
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
    let root = workspace_root().join("frontend").join("i18n");
    let english = read_language(&root.join("en"));
    assert!(
        !english.is_empty(),
        "no English catalogue in {}",
        root.display()
    );
    let mut languages = 0;
    let mut problems = Vec::new();
    for entry in std::fs::read_dir(&root).expect("frontend/i18n") {
        let dir = entry.expect("a folder entry").path();
        let Some(lang) = dir.file_name().and_then(|n| n.to_str()).map(str::to_string) else {
            continue;
        };
        if !dir.is_dir() {
            continue;
        }
        languages += 1;
        let catalogue = read_language(&dir);
        for (page, keys) in &english {
            let Some(translated) = catalogue.get(page) else {
                problems.push(format!("{lang}: no {page}.json"));
                continue;
            };
            for (key, text) in keys {
                match translated.get(key) {
                    None => problems.push(format!("{lang}/{page}.json lacks {key}")),
                    Some(t) if t.trim().is_empty() => {
                        problems.push(format!("{lang}/{page}.json: {key} is empty"));
                    }
                    Some(t) if placeholders(t) != placeholders(text) => problems.push(format!(
                        "{lang}/{page}.json: {key} has placeholders {:?}, English has {:?}",
                        placeholders(t),
                        placeholders(text)
                    )),
                    Some(_) => {}
                }
            }
            for key in translated.keys().filter(|k| !keys.contains_key(*k)) {
                problems.push(format!("{lang}/{page}.json has {key}, which English lacks"));
            }
        }
    }
    assert!(
        languages >= 2,
        "only {languages} language folder(s) in {}",
        root.display()
    );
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
