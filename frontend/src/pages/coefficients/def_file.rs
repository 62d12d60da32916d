//! `.def` files in the browser: import checked by the shared reader before anything can be
//! sent, and export written by the shared writer as a download. Nothing goes to the server.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::coefficients::{Coefficients, DefError, check_def, write_def};
use wasm_bindgen::JsCast;
use wasm_bindgen_futures::JsFuture;
use web_sys::HtmlInputElement;

use super::def_errors::def_error_text;
use super::editor::{Editor, Origin};
use crate::i18n::{t, tf};

/// A file that could not be read, with every problem the reader found.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportFailure {
    pub file: String,
    pub errors: Vec<DefError>,
}

/// A file chooser; a good file fills the editor, a broken one leaves it as it was and lists
/// its problems in `failure`.
#[component]
pub fn ImportDef(editor: Editor, failure: RwSignal<Option<ImportFailure>>) -> impl IntoView {
    let change = move |ev: leptos::ev::Event| {
        let Some(input) = ev
            .target()
            .and_then(|t| t.dyn_into::<HtmlInputElement>().ok())
        else {
            return;
        };
        let Some(file) = input.files().and_then(|files| files.get(0)) else {
            return;
        };
        // Cleared so that choosing the same file again (after fixing it) reads it again.
        input.set_value("");
        let name = file.name();
        spawn_local(async move {
            let text = match JsFuture::from(file.text()).await {
                Ok(text) => text.as_string().unwrap_or_default(),
                Err(_) => {
                    failure.set(Some(ImportFailure {
                        file: name,
                        errors: Vec::new(),
                    }));
                    return;
                }
            };
            match check_def(&text) {
                Ok(coefficients) => {
                    failure.set(None);
                    editor.load(&coefficients, Origin::File(name));
                }
                Err(errors) => failure.set(Some(ImportFailure { file: name, errors })),
            }
        });
    };
    view! {
        <label class="file-button">
            <span>{move || t("coefficients.import")}</span>
            <input type="file" id="import-def" accept=".def,.DEF,.txt,text/plain" on:change=change />
        </label>
    }
}

/// The problems of a broken file, by line; says plainly that nothing was sent.
#[component]
pub fn ImportErrors(failure: RwSignal<Option<ImportFailure>>) -> impl IntoView {
    move || {
        failure.get().map(|f| {
            let items: Vec<String> = if f.errors.is_empty() {
                vec![t("coefficients.import_unreadable")]
            } else {
                f.errors.iter().map(def_error_text).collect()
            };
            view! {
                <div class="import-errors" id="import-errors" role="alert">
                    <strong>{tf("coefficients.import_failed", &[("file", f.file.clone())])}</strong>
                    <ul>{items.into_iter().map(|e| view! { <li>{e}</li> }).collect_view()}</ul>
                    <p>{t("coefficients.import_nothing_sent")}</p>
                    <button on:click=move |_| failure.set(None)>{t("coefficients.dismiss")}</button>
                </div>
            }
        })
    }
}

/// Offers `coefficients` as a `.def` download named `file_name`.
pub fn download_def(coefficients: &Coefficients, file_name: &str) -> Result<(), String> {
    let text = write_def(coefficients).map_err(|e| e.to_string())?;
    download_text(&text, file_name)
}

/// Offers `text` as a download (a temporary object URL clicked through a hidden link).
pub fn download_text(text: &str, file_name: &str) -> Result<(), String> {
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("no document")?;
    let parts = js_sys::Array::of1(&text.into());
    let options = web_sys::BlobPropertyBag::new();
    options.set_type("text/plain");
    let blob = web_sys::Blob::new_with_str_sequence_and_options(&parts, &options)
        .map_err(|_| "cannot make the file")?;
    let url =
        web_sys::Url::create_object_url_with_blob(&blob).map_err(|_| "cannot make the file")?;
    let link = document
        .create_element("a")
        .ok()
        .and_then(|e| e.dyn_into::<web_sys::HtmlAnchorElement>().ok())
        .ok_or("cannot make the link")?;
    link.set_href(&url);
    link.set_download(file_name);
    link.click();
    // The download reads the URL after this task: revoke it a little later.
    set_timeout(
        move || {
            let _ = web_sys::Url::revoke_object_url(&url);
        },
        std::time::Duration::from_secs(2),
    );
    Ok(())
}
