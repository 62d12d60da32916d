//! The `comparison` step: the day before and/or the day after, each a day this server recorded
//! and the reference magnetometer's IAGA-2002 file of that day. The server compares them with
//! the shared core and keeps the reports in the session (and its certificate). The Compare
//! page shows the same comparison with its plots.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{CalibrationAction, ComparisonDay, RecordedDay};
use wasm_bindgen::JsCast;
use wasm_bindgen_futures::JsFuture;
use web_sys::HtmlInputElement;

use super::session::Session;
use crate::api::Fetched;
use crate::i18n::t;

/// One day's choice: the recording's name and the reference file (name, text).
#[derive(Debug, Clone, Default, PartialEq)]
struct DayChoice {
    recording: String,
    reference: Option<(String, String)>,
}

impl DayChoice {
    fn day(&self) -> Option<ComparisonDay> {
        let (_, text) = self.reference.as_ref()?;
        (!self.recording.is_empty()).then(|| ComparisonDay {
            recording: self.recording.clone(),
            reference_iaga: text.clone(),
            pairs: Vec::new(),
        })
    }
}

#[component]
fn DayPicker(
    /// `before` or `after`, for ids.
    which: &'static str,
    label_key: &'static str,
    days: Signal<Vec<RecordedDay>>,
    choice: RwSignal<DayChoice>,
) -> impl IntoView {
    let pick = move |ev: leptos::ev::Event| {
        let name = event_target_value(&ev);
        choice.update(|c| c.recording = name);
    };
    let upload = move |ev: leptos::ev::Event| {
        let Some(input) = ev
            .target()
            .and_then(|t| t.dyn_into::<HtmlInputElement>().ok())
        else {
            return;
        };
        let Some(file) = input.files().and_then(|f| f.get(0)) else {
            return;
        };
        let name = file.name();
        spawn_local(async move {
            if let Ok(text) = JsFuture::from(file.text()).await {
                let text = text.as_string().unwrap_or_default();
                choice.update(|c| c.reference = Some((name, text)));
            }
        });
    };
    view! {
        <fieldset class="comparison-day" id=format!("comparison-{which}")>
            <legend>{move || t(label_key)}</legend>
            <label class="field">
                <span>{move || t("compare.recording.label")}</span>
                <select id=format!("comparison-{which}-recording") on:change=pick>
                    <option value="" selected=true>{move || t("compare.recording.choose")}</option>
                    {move || days.get().into_iter().map(|d| {
                        let label = format!("{} · {}", d.date, d.name);
                        view! { <option value=d.name>{label}</option> }
                    }).collect_view()}
                </select>
            </label>
            <label class="file-button">
                <span>{move || t("compare.upload_reference")}</span>
                <input type="file" id=format!("comparison-{which}-reference") accept=".sec,.min,.txt,.iaga" on:change=upload />
            </label>
            <span class="muted">{move || choice.get().reference.map(|(name, _)| name)}</span>
        </fieldset>
    }
}

/// The two days and the button that records them.
#[component]
pub fn ComparisonForm() -> impl IntoView {
    let session = Session::use_context();
    let recordings = Fetched::<Vec<RecordedDay>>::new(|| "/api/recordings".into());
    let days = Signal::derive(move || recordings.get().and_then(Result::ok).unwrap_or_default());
    let before = RwSignal::new(DayChoice::default());
    let after = RwSignal::new(DayChoice::default());
    let error = RwSignal::new(None::<String>);
    let ready = move || before.with(|b| b.day().is_some()) || after.with(|a| a.day().is_some());
    let record = move |_| {
        let action = CalibrationAction::Compare {
            before: before.with_untracked(DayChoice::day),
            after: after.with_untracked(DayChoice::day),
            note: None,
        };
        session.sending.set(true);
        error.set(None);
        spawn_local(async move {
            let result = session.act(action).await;
            session.sending.set(false);
            if let Err(message) = result {
                error.set(Some(message));
            }
        });
    };
    view! {
        <div class="comparison-form">
            <p class="muted">{move || t("calibrate.comparison.note")}</p>
            <DayPicker which="before" label_key="compare.before" days=days choice=before />
            <DayPicker which="after" label_key="compare.after" days=days choice=after />
            <div class="action">
                <button class="primary big" data-action="compare"
                    disabled=move || !ready() || session.sending.get()
                    on:click=record>
                    {move || t("calibrate.action.compare")}
                </button>
                {move || error.get().map(|e| view! { <p class="action-error bad" role="alert" data-for="compare">{e}</p> })}
            </div>
        </div>
    }
}
