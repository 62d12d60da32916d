//! A modal question before anything that cannot be taken back (a coefficient write, an abort,
//! taking control from a colleague). Keyboard: focus starts on Cancel, Escape cancels, Tab
//! moves between the two buttons.

use leptos::html::Button;
use leptos::prelude::*;

use crate::i18n::t;

/// Rendered while the question is open; the caller shows and hides it.
#[component]
pub fn ConfirmDialog(
    /// Element id of the dialog (tests and labels use it).
    id: &'static str,
    /// The question, as a heading.
    #[prop(into)]
    title: Signal<String>,
    /// The label of the confirming button (say what it does: "Write", "Abort").
    #[prop(into)]
    confirm_label: Signal<String>,
    /// Called when the operator confirms.
    on_confirm: Callback<()>,
    /// Called on Cancel or Escape.
    on_cancel: Callback<()>,
    /// Whether the confirm button is disabled (e.g. a required reason is empty).
    #[prop(optional, into)]
    confirm_disabled: Signal<bool>,
    /// What the operator needs to know to decide.
    children: Children,
) -> impl IntoView {
    let cancel_ref = NodeRef::<Button>::new();
    Effect::new(move |_| {
        if let Some(button) = cancel_ref.get() {
            let _ = button.focus();
        }
    });
    let title_id = format!("{id}-title");
    let heading_id = title_id.clone();
    view! {
        <div class="dialog-backdrop">
            <div class="dialog" id=id role="dialog" aria-modal="true" aria-labelledby=title_id
                on:keydown=move |ev: leptos::ev::KeyboardEvent| {
                    if ev.key() == "Escape" {
                        on_cancel.run(());
                    }
                }>
                <h3 id=heading_id>{move || title.get()}</h3>
                <div class="dialog-body">{children()}</div>
                <div class="dialog-buttons">
                    <button class="secondary dialog-cancel" node_ref=cancel_ref
                        on:click=move |_| on_cancel.run(())>{move || t("common.cancel")}</button>
                    <button class="primary dialog-confirm" disabled=move || confirm_disabled.get()
                        on:click=move |_| on_confirm.run(())>{move || confirm_label.get()}</button>
                </div>
            </div>
        </div>
    }
}
