//! Every string the pages show goes through one catalogue: `t("page.key")`.
//!
//! The catalogue of a language is one JSON file, `frontend/i18n/<lang>.json`, a flat object of
//! key → text (keys start with the page's name). Trunk copies the files into the bundle
//! (`dist/i18n/`) and the page fetches its language's from the server it came from, so it works
//! offline on the observatory LAN; a browser downloads only its own language, and a language
//! added costs the `.wasm` nothing. A third language is one more file and one more variant in
//! [`Lang`]. English is always loaded: a key missing in a language falls back to it, and a key
//! missing everywhere shows as itself, so a gap is visible, never blank.
//!
//! The app mounts once English and the remembered language are loaded ([`load_for_start`]);
//! switching language loads the new one first, then switches ([`set_language`]). A catalogue's
//! address carries a hash of all catalogues (`?v=…`, from `build.rs`), because the server
//! lets browsers keep bundle files for good: new texts get a new address.
//!
//! Placeholders are `{name}`, filled by [`tf`]. The chosen language is remembered in the
//! browser (`localStorage["taratura.lang"]`).

use std::cell::RefCell;
use std::collections::HashMap;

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
        LANGUAGES.iter().copied().find(|l| l.code() == code)
    }
}

/// Every language, in the switch's order.
const LANGUAGES: &[Lang] = &[Lang::En, Lang::It];

/// Changes whenever a catalogue file does (see `build.rs`).
const CATALOGUE_HASH: &str = env!("TARATURA_I18N_HASH");

const STORAGE_KEY: &str = "taratura.lang";

thread_local! {
    /// The loaded languages: code → key → text.
    static LOADED: RefCell<HashMap<&'static str, HashMap<String, String>>> =
        RefCell::new(HashMap::new());
}

/// Fetches the catalogue of `lang` unless it is loaded already. One that cannot be fetched or
/// is not a flat JSON object of strings is reported on the console and left out: its keys then
/// fall back to English, or show as themselves.
async fn load(lang: Lang) {
    if LOADED.with(|l| l.borrow().contains_key(lang.code())) {
        return;
    }
    let path = format!("/i18n/{}.json?v={CATALOGUE_HASH}", lang.code());
    let table = match crate::api::get_json::<HashMap<String, String>>(&path).await {
        Ok(table) => table,
        Err(e) => {
            leptos::logging::error!("the interface's texts, {path}: {e}");
            HashMap::new()
        }
    };
    LOADED.with(|l| l.borrow_mut().insert(lang.code(), table));
}

/// The language the browser remembers (default English).
fn remembered() -> Lang {
    window()
        .local_storage()
        .ok()
        .flatten()
        .and_then(|s| s.get_item(STORAGE_KEY).ok().flatten())
        .and_then(|code| Lang::from_code(&code))
        .unwrap_or(Lang::En)
}

/// Loads English and the remembered language: what the first view needs.
pub async fn load_for_start() {
    futures::future::join(load(Lang::En), load(remembered())).await;
}

/// The current language, shared by every component.
#[derive(Debug, Clone, Copy)]
pub struct Language(pub RwSignal<Lang>);

/// Puts the language in context, from the browser's memory (default English).
pub fn provide_language() {
    let lang = remembered();
    if let Some(root) = document().document_element() {
        let _ = root.set_attribute("lang", lang.code());
    }
    provide_context(Language(RwSignal::new(lang)));
}

/// Switches the language, once its texts are loaded, and remembers it.
pub fn set_language(lang: Lang) {
    let Some(Language(signal)) = use_context::<Language>() else {
        return;
    };
    leptos::task::spawn_local(async move {
        load(lang).await;
        signal.set(lang);
        if let Some(storage) = window().local_storage().ok().flatten() {
            let _ = storage.set_item(STORAGE_KEY, lang.code());
        }
        if let Some(root) = document().document_element() {
            let _ = root.set_attribute("lang", lang.code());
        }
    });
}

/// The current language (reactive).
pub fn language() -> Lang {
    use_context::<Language>().map_or(Lang::En, |Language(l)| l.get())
}

/// Every language, for the switch.
pub fn languages() -> impl Iterator<Item = Lang> {
    LANGUAGES.iter().copied()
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
    LOADED.with(|loaded| {
        let loaded = loaded.borrow();
        loaded
            .get(lang.code())
            .and_then(|c| c.get(key))
            .or_else(|| loaded.get(Lang::En.code()).and_then(|c| c.get(key)))
            .cloned()
            .unwrap_or_else(|| key.to_string())
    })
}
