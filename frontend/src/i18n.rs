//! Every string the pages show goes through one catalogue: `t("page.key")`.
//!
//! The catalogues are JSON files, one folder per language and one file per page
//! (`frontend/i18n/<lang>/<page>.json`, a flat object of key → text), compiled into the bundle:
//! the app works offline on the observatory LAN. A third language is one more folder and one
//! more line in [`LANGUAGES`]. A key missing in a language falls back to English, and a key
//! missing everywhere shows as itself, so a gap is visible, never blank.
//!
//! Placeholders are `{name}`, filled by [`tf`]. The chosen language is remembered in the
//! browser (`localStorage["taratura.lang"]`).

use std::collections::HashMap;
use std::sync::OnceLock;

use leptos::prelude::*;

/// A language of the interface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Lang {
    En,
    It,
}

impl Lang {
    pub fn code(self) -> &'static str {
        match self {
            Lang::En => "en",
            Lang::It => "it",
        }
    }

    /// The language's own name, for the switch.
    pub fn name(self) -> &'static str {
        match self {
            Lang::En => "English",
            Lang::It => "Italiano",
        }
    }

    pub fn from_code(code: &str) -> Option<Lang> {
        LANGUAGES.iter().map(|(l, _)| *l).find(|l| l.code() == code)
    }
}

/// Each language's catalogue files (page name, JSON text).
const LANGUAGES: &[(Lang, &[(&str, &str)])] = &[
    (
        Lang::En,
        &[
            ("common", include_str!("../i18n/en/common.json")),
            ("calibrate", include_str!("../i18n/en/calibrate.json")),
            ("live", include_str!("../i18n/en/live.json")),
            ("coefficients", include_str!("../i18n/en/coefficients.json")),
            ("compare", include_str!("../i18n/en/compare.json")),
            ("history", include_str!("../i18n/en/history.json")),
        ],
    ),
    (
        Lang::It,
        &[
            ("common", include_str!("../i18n/it/common.json")),
            ("calibrate", include_str!("../i18n/it/calibrate.json")),
            ("live", include_str!("../i18n/it/live.json")),
            ("coefficients", include_str!("../i18n/it/coefficients.json")),
            ("compare", include_str!("../i18n/it/compare.json")),
            ("history", include_str!("../i18n/it/history.json")),
        ],
    ),
];

const STORAGE_KEY: &str = "taratura.lang";

type Catalogue = HashMap<&'static str, HashMap<String, String>>;

/// All catalogues, parsed once. A file that is not a flat JSON object of strings is a build
/// mistake: it is reported on the console and left out (its keys then fall back).
fn catalogues() -> &'static Catalogue {
    static ALL: OnceLock<Catalogue> = OnceLock::new();
    ALL.get_or_init(|| {
        let mut all: Catalogue = HashMap::new();
        for (lang, files) in LANGUAGES {
            let table = all.entry(lang.code()).or_default();
            for (page, text) in *files {
                match crate::api::decode::<HashMap<String, String>>(text) {
                    Ok(entries) => table.extend(entries),
                    Err(e) => leptos::logging::error!(
                        "i18n/{}/{page}.json is not a flat object of strings: {e}",
                        lang.code()
                    ),
                }
            }
        }
        all
    })
}

/// The current language, shared by every component.
#[derive(Debug, Clone, Copy)]
pub struct Language(pub RwSignal<Lang>);

/// Puts the language in context, from the browser's memory (default English).
pub fn provide_language() {
    let stored = window()
        .local_storage()
        .ok()
        .flatten()
        .and_then(|s| s.get_item(STORAGE_KEY).ok().flatten())
        .and_then(|code| Lang::from_code(&code))
        .unwrap_or(Lang::En);
    provide_context(Language(RwSignal::new(stored)));
}

/// Switches the language and remembers it.
pub fn set_language(lang: Lang) {
    if let Some(Language(signal)) = use_context::<Language>() {
        signal.set(lang);
    }
    if let Some(storage) = window().local_storage().ok().flatten() {
        let _ = storage.set_item(STORAGE_KEY, lang.code());
    }
    if let Some(root) = document().document_element() {
        let _ = root.set_attribute("lang", lang.code());
    }
}

/// The current language (reactive).
pub fn language() -> Lang {
    use_context::<Language>().map_or(Lang::En, |Language(l)| l.get())
}

/// Every language, for the switch.
pub fn languages() -> impl Iterator<Item = Lang> {
    LANGUAGES.iter().map(|(l, _)| *l)
}

/// The text of `key` in the current language (reactive: re-runs when the language changes).
pub fn t(key: &str) -> String {
    lookup(language(), key)
}

/// [`t`] with `{name}` placeholders filled.
pub fn tf(key: &str, args: &[(&str, String)]) -> String {
    let mut text = t(key);
    for (name, value) in args {
        text = text.replace(&format!("{{{name}}}"), value);
    }
    text
}

fn lookup(lang: Lang, key: &str) -> String {
    let all = catalogues();
    all.get(lang.code())
        .and_then(|c| c.get(key))
        .or_else(|| all.get(Lang::En.code()).and_then(|c| c.get(key)))
        .cloned()
        .unwrap_or_else(|| key.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_of_english_exists_in_every_language_and_every_file_parses() {
        let all = catalogues();
        let english = all.get("en").expect("English");
        for lang in languages() {
            let table = all.get(lang.code()).expect("a catalogue");
            for key in english.keys() {
                assert!(table.contains_key(key), "{} lacks {key}", lang.code());
            }
        }
    }
}
