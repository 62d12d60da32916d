//! The language switch in the top bar: every string follows it at once, and the browser
//! remembers the choice.

use leptos::prelude::*;

use crate::i18n::{Lang, language, languages, set_language, t};

/// A `<select>` of the interface languages. No props.
#[component]
pub fn LanguageSwitch() -> impl IntoView {
    let change = move |ev: leptos::ev::Event| {
        if let Some(lang) = Lang::from_code(&event_target_value(&ev)) {
            set_language(lang);
        }
    };
    view! {
        <label class="language">
            <span class="sr-only">{move || t("common.language")}</span>
            <select id="language" on:change=change aria-label=move || t("common.language")>
                {languages()
                    .map(|lang| view! {
                        <option value=lang.code() selected=move || language() == lang>
                            {lang.name()}
                        </option>
                    })
                    .collect_view()}
            </select>
        </label>
    }
}
