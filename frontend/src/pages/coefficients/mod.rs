//! The Coefficients page: the 20 coefficients the instrument holds, a set prepared beside them
//! (edited, imported from a `.def`, or a backup restored), its diff, and the write with
//! confirmation. Everything is checked in the browser by the shared core before anything is
//! sent; the server checks again.

mod access;
mod def_errors;
mod def_file;
mod editor;
mod meaning;
mod snapshots;
mod table;
mod write_dialog;

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{CommandOutcome, InstrumentCommand, UserInfo};
use taratura_shared::coefficients::Coefficients as CoefficientSet;

use crate::api::{Fetched, post_json};
use crate::i18n::{t, tf};
use crate::live::LiveFeed;
use access::{Access, AccessNote};
use def_file::{ImportDef, ImportErrors, ImportFailure};
pub(crate) use def_file::{download_def, download_text};
use editor::{Editor, Origin};
use snapshots::Snapshots;
use table::CoefficientTable;
use taratura_shared::time_text::format_utc;
use write_dialog::{Proposal, WriteDialog};

#[component]
pub fn Coefficients() -> impl IntoView {
    let feed = LiveFeed::use_context();
    let me = Fetched::<UserInfo>::new(|| "/api/me".into());
    let access = Memo::new(move |_| {
        let user = me.get().and_then(Result::ok);
        let controller = feed
            .status
            .with(|s| s.as_ref().and_then(|s| s.controller.clone()));
        Access::from(user.as_ref(), controller.as_deref())
    });
    let instrument = Memo::new(move |_| {
        feed.status
            .with(|s| s.as_ref().and_then(|s| s.coefficients))
    });
    let editor = Editor::new();
    let failure = RwSignal::new(None::<ImportFailure>);
    let proposal = RwSignal::new(None::<Proposal>);
    let refresh_snapshots = RwSignal::new(0u32);
    let message = RwSignal::new(None::<(bool, String)>);

    // Unless the operator is preparing something else, the prepared set follows the
    // instrument's (after a read, after a write, when another operator writes).
    Effect::new(move |_| {
        if let Some(held) = instrument.get()
            && editor.origin.get_untracked() == Origin::Instrument
        {
            editor.load(&held, Origin::Instrument);
        }
    });

    let read = move |_| {
        message.set(Some((true, t("coefficients.reading"))));
        spawn_local(async move {
            match post_json::<_, CommandOutcome>(
                "/api/instrument/commands",
                &InstrumentCommand::ReadCoefficients,
            )
            .await
            {
                Ok(CommandOutcome::Coefficients { coefficients }) => {
                    editor.load(&coefficients, Origin::Instrument);
                    message.set(Some((true, t("coefficients.read_done"))));
                }
                Ok(other) => message.set(Some((false, format!("{other:?}")))),
                Err(e) => message.set(Some((
                    false,
                    tf("coefficients.read_failed", &[("message", e)]),
                ))),
            }
        });
    };
    let revert = move |_| {
        failure.set(None);
        match instrument.get_untracked() {
            Some(held) => editor.load(&held, Origin::Instrument),
            None => editor.origin.set(Origin::Instrument),
        }
    };
    let export = move |_| {
        let Some(set) = editor.coefficients() else {
            message.set(Some((false, t("coefficients.export_invalid"))));
            return;
        };
        if let Err(e) = download_def(
            &set,
            &export_name(
                feed.status
                    .with_untracked(|s| s.as_ref().and_then(|s| s.station)),
            ),
        ) {
            message.set(Some((
                false,
                tf("coefficients.export_failed", &[("message", e)]),
            )));
        }
    };
    let write = move |_| {
        if let Some(coefficients) = editor.coefficients() {
            proposal.set(Some(Proposal {
                coefficients,
                origin: editor.origin.get_untracked(),
            }));
        }
    };
    let on_written = Callback::new(move |read_back: CoefficientSet| {
        editor.load(&read_back, Origin::Instrument);
        refresh_snapshots.update(|n| *n += 1);
    });
    let can_edit = Signal::derive(move || access.get().can_edit());
    let can_command = Signal::derive(move || access.get().can_command());
    let prepared_differs = move || match (instrument.get(), editor.coefficients()) {
        (Some(held), Some(prepared)) => !held.diff(&editor::as_stored(&prepared)).is_empty(),
        (None, Some(_)) => true,
        _ => false,
    };

    view! {
        <div class="coefficients-page">
            <section class="panel" id="coefficients">
                <div class="panel-head">
                    <h2>{move || t("coefficients.title")}</h2>
                    <Show when=move || can_edit.get()>
                        <span class="muted origin" id="prepared-origin">{move || origin_label(&editor.origin.get())}</span>
                    </Show>
                </div>
                <AccessNote access=access />
                {move || instrument.get().is_none().then(|| view! {
                    <p class="muted" id="not-read">{t("coefficients.not_read")}</p>
                })}
                <div class="toolbar">
                    <Show when=move || can_command.get()>
                        <button id="read-coefficients" on:click=read>{move || t("coefficients.read")}</button>
                    </Show>
                    <Show when=move || can_edit.get()>
                        <ImportDef editor=editor failure=failure />
                    </Show>
                    <button id="export-def" on:click=export>{move || t("coefficients.export")}</button>
                    <Show when=move || can_edit.get() && editor.origin.get() != Origin::Instrument>
                        <button id="revert" on:click=revert>{move || t("coefficients.revert")}</button>
                    </Show>
                    <Show when=move || can_command.get()>
                        <button class="primary" id="write-coefficients"
                            disabled=move || editor.coefficients().is_none() || !prepared_differs()
                            on:click=write>{move || t("coefficients.write.open")}</button>
                    </Show>
                </div>
                {move || message.get().map(|(ok, text)| view! {
                    <p id="coefficients-message" class=if ok { "muted" } else { "bad" }>{text}</p>
                })}
                <ImportErrors failure=failure />
                <CoefficientTable editor=editor instrument=instrument editable=can_edit />
            </section>
            <WriteDialog proposal=proposal instrument=instrument on_written=on_written />
            <Snapshots refresh=refresh_snapshots can_restore=can_command proposal=proposal />
        </div>
    }
}

fn origin_label(origin: &Origin) -> String {
    match origin {
        Origin::Instrument => t("coefficients.origin.instrument"),
        Origin::File(name) => tf("coefficients.origin.file", &[("file", name.clone())]),
        Origin::Snapshot(id) => tf("coefficients.origin.snapshot", &[("id", id.to_string())]),
        Origin::Edited => t("coefficients.origin.edited"),
    }
}

/// `LEMI025_007_2026-12-12.def`: the station and the day (UT) the file was made.
fn export_name(station: Option<u8>) -> String {
    let day = chrono::DateTime::from_timestamp_millis(js_sys::Date::now() as i64)
        .map(|t| format_utc(&t, "%Y-%m-%d"))
        .unwrap_or_default();
    match station {
        Some(s) => format!("LEMI025_{s:03}_{day}.def"),
        None => format!("LEMI025_{day}.def"),
    }
}
