//! Who holds control of the instrument, always in the top bar, with "Take control" for
//! operators. Taking it from another operator is a deliberate act: it asks first, and the
//! server records it in the audit trail.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{ControlStatus, TakeControl};

use crate::api::{get_json, post_json};
use crate::components::ConfirmDialog;
use crate::i18n::{t, tf};
use crate::live::LiveFeed;
use crate::me::Me;

/// Shown in the top bar. No props.
#[component]
pub fn ControlBar() -> impl IntoView {
    let feed = LiveFeed::use_context();
    let me = Me::use_context();
    // The status message carries the holder; until one arrives, ask once.
    let fetched = RwSignal::new(None::<Option<String>>);
    spawn_local(async move {
        if let Ok(status) = get_json::<ControlStatus>("/api/control").await {
            fetched.set(Some(status.holder));
        }
    });
    let holder = Memo::new(move |_| match feed.status.get() {
        Some(status) => status.controller,
        None => fetched.get().flatten(),
    });
    let error = RwSignal::new(None::<String>);
    let asking_force = RwSignal::new(false);

    let take = move |force: bool| {
        spawn_local(async move {
            match post_json::<_, ControlStatus>("/api/control/take", &TakeControl { force }).await {
                Ok(status) => {
                    error.set(None);
                    fetched.set(Some(status.holder.clone()));
                    // The live status follows; meanwhile show the answer.
                    feed.status.update(|s| {
                        if let Some(s) = s {
                            s.controller = status.holder;
                        }
                    });
                }
                Err(message) => error.set(Some(message)),
            }
        });
    };
    let held_by_me = move || holder.get().is_some() && holder.get() == me.name();
    let held_by_other = move || holder.get().is_some() && !held_by_me();

    view! {
        <div class="control-bar" id="control-bar">
            <span id="control-holder" class=move || if held_by_me() { "holder mine" } else { "holder" }>
                {move || match holder.get() {
                    Some(name) => tf("common.control_held_by", &[("name", name)]),
                    None => t("common.control_free"),
                }}
            </span>
            <Show when=move || me.is_operator() && !held_by_me()>
                <button id="take-control" class="take-control"
                    on:click=move |_| if held_by_other() { asking_force.set(true) } else { take(false) }>
                    {move || t("common.take_control")}
                </button>
            </Show>
            {move || error.get().map(|e| view! { <span class="bad control-error" role="alert">{e}</span> })}
            <Show when=move || asking_force.get()>
                <ConfirmDialog
                    id="force-control-dialog"
                    title=Signal::derive(move || t("common.force_control_title"))
                    confirm_label=Signal::derive(move || t("common.force_control_confirm"))
                    on_confirm=Callback::new(move |_| { asking_force.set(false); take(true); })
                    on_cancel=Callback::new(move |_| asking_force.set(false))
                >
                    <p>{move || tf("common.force_control_text", &[("name", holder.get().unwrap_or_default())])}</p>
                </ConfirmDialog>
            </Show>
        </div>
    }
}
