//! One comparison (before or after the calibration): choose the candidate and the reference,
//! pair their elements, and read the statistics and the plots.

use std::sync::Arc;

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::RecordedDay;
use taratura_shared::comparison::{
    ComparisonReport, ElementPair, PairedSample, Precision, compare_iaga_with, paired_series,
};
use wasm_bindgen::JsCast;
use web_sys::HtmlInputElement;

use super::load::{Loaded, cadence_for, fetch_recording, file_bytes, parse_upload};
use super::pairing::{PairingEditor, default_pairs, elements, measured_elements};
use super::plots::PairPlots;
use super::table::StatisticsTable;
use crate::api::Fetched;
use crate::i18n::{t, tf};

/// A candidate that is converted from 10 Hz data, so that it can be converted again at the
/// reference's cadence when the reference changes.
#[derive(Debug, Clone, PartialEq)]
enum TenHzSource {
    Recording(String),
    LemiBin { name: String, bytes: Arc<Vec<u8>> },
}

/// The comparison's result: the core's report and, per compared pair, the paired samples.
#[derive(Debug, Clone, PartialEq)]
struct Outcome {
    report: ComparisonReport,
    plots: Vec<(String, String, Vec<PairedSample>)>,
}

fn compare(
    reference: &Loaded,
    candidate: &Loaded,
    pairs: &[ElementPair],
    any_station: bool,
    align_time: bool,
) -> Result<Outcome, String> {
    if pairs.is_empty() {
        return Err(t("compare.error.no_pairs"));
    }
    // A conversion's station code is only its label: it stands beside the reference.
    let precision = Precision {
        any_station: any_station || candidate.converted,
        align_time,
        ..Precision::default()
    };
    let report = compare_iaga_with(&reference.file, &candidate.file, pairs, &precision)
        .map_err(|e| e.to_string())?;
    let mut plots = Vec::with_capacity(report.elements.len());
    for element in &report.elements {
        let pair = ElementPair {
            reference: element.reference_element.clone(),
            candidate: element.candidate_element.clone(),
        };
        let samples =
            paired_series(&reference.file, &candidate.file, &pair).map_err(|e| e.to_string())?;
        let name = if pair.reference == pair.candidate {
            pair.candidate.clone()
        } else {
            format!("{} ↔ {}", pair.candidate, pair.reference)
        };
        plots.push((name, pair.candidate, samples));
    }
    Ok(Outcome { report, plots })
}

fn chosen_file(ev: &leptos::ev::Event) -> Option<web_sys::File> {
    let input = ev.target()?.dyn_into::<HtmlInputElement>().ok()?;
    let file = input.files()?.get(0)?;
    // Cleared so that choosing the same file again (after fixing it) reads it again.
    input.set_value("");
    Some(file)
}

#[component]
pub fn ComparisonSide(
    /// `before` or `after`: the ids of the side's controls start with it.
    side: &'static str,
    /// The catalogue key of the side's title.
    title_key: &'static str,
    /// Where the side publishes its report, for the before/after summary.
    published: RwSignal<Option<ComparisonReport>>,
) -> impl IntoView {
    let recordings = Fetched::<Vec<RecordedDay>>::new(|| "/api/recordings".into());
    let candidate = RwSignal::new(None::<Loaded>);
    let reference = RwSignal::new(None::<Loaded>);
    let ten_hz = RwSignal::new(None::<TenHzSource>);
    let candidate_error = RwSignal::new(None::<String>);
    let reference_error = RwSignal::new(None::<String>);
    let loading = RwSignal::new(false);
    let pairs = RwSignal::new(Vec::<ElementPair>::new());
    let any_station = RwSignal::new(false);
    let align_time = RwSignal::new(false);

    // A 10 Hz candidate is converted at the reference's cadence, again whenever it changes.
    let reference_cadence =
        Memo::new(move |_| reference.with(|r| r.as_ref().and_then(Loaded::cadence_s)));
    Effect::new(move |_| {
        let Some(source) = ten_hz.get() else { return };
        let cadence = cadence_for(reference_cadence.get());
        loading.set(true);
        spawn_local(async move {
            let loaded = match &source {
                TenHzSource::Recording(name) => fetch_recording(name, cadence).await,
                TenHzSource::LemiBin { name, bytes } => parse_upload(name, bytes, cadence, true),
            };
            // A newer choice wins over this one.
            if ten_hz.get_untracked().as_ref() == Some(&source) {
                match loaded {
                    Ok(loaded) => {
                        candidate.set(Some(loaded));
                        candidate_error.set(None);
                    }
                    Err(e) => {
                        candidate.set(None);
                        candidate_error.set(Some(e));
                    }
                }
                loading.set(false);
            }
        });
    });
    // New files: the default pairing of their elements.
    Effect::new(move |_| {
        let defaults = match (reference.get(), candidate.get()) {
            (Some(r), Some(c)) => {
                default_pairs(&measured_elements(&r.file), &measured_elements(&c.file))
            }
            _ => Vec::new(),
        };
        pairs.set(defaults);
    });
    let outcome = Memo::new(move |_| {
        let (r, c) = (reference.get()?, candidate.get()?);
        let any_station = any_station.get();
        let align_time = align_time.get();
        Some(pairs.with(|pairs| compare(&r, &c, pairs, any_station, align_time)))
    });

    Effect::new(move |_| {
        published.set(outcome.with(|o| {
            o.as_ref()
                .and_then(|r| r.as_ref().ok())
                .map(|o| o.report.clone())
        }));
    });

    let choose_recording = move |ev: leptos::ev::Event| {
        let name = event_target_value(&ev);
        if name.is_empty() {
            return;
        }
        ten_hz.set(Some(TenHzSource::Recording(name)));
    };
    let upload_candidate = move |ev: leptos::ev::Event| {
        let Some(file) = chosen_file(&ev) else { return };
        let name = file.name();
        spawn_local(async move {
            let bytes = match file_bytes(&file).await {
                Ok(bytes) => bytes,
                Err(e) => {
                    candidate_error.set(Some(e));
                    return;
                }
            };
            if bytes.starts_with(b"LemiBin") {
                ten_hz.set(Some(TenHzSource::LemiBin {
                    name,
                    bytes: Arc::new(bytes),
                }));
                return;
            }
            ten_hz.set(None);
            match parse_upload(&name, &bytes, cadence_for(None), false) {
                Ok(loaded) => {
                    candidate.set(Some(loaded));
                    candidate_error.set(None);
                }
                Err(e) => {
                    candidate.set(None);
                    candidate_error.set(Some(e));
                }
            }
        });
    };
    let upload_reference = move |ev: leptos::ev::Event| {
        let Some(file) = chosen_file(&ev) else { return };
        let name = file.name();
        spawn_local(async move {
            let loaded = match file_bytes(&file).await {
                Ok(bytes) => parse_upload(&name, &bytes, cadence_for(None), false),
                Err(e) => Err(e),
            };
            match loaded {
                Ok(loaded) => {
                    reference.set(Some(loaded));
                    reference_error.set(None);
                }
                Err(e) => {
                    reference.set(None);
                    reference_error.set(Some(e));
                }
            }
        });
    };

    let recording_options = move || {
        recordings.get().map(|answer| match answer {
            Ok(days) if !days.is_empty() => days
                .into_iter()
                .map(|day| {
                    let size = if day.bytes >= 1_000_000 {
                        format!("{:.1} MB", day.bytes as f64 / 1e6)
                    } else {
                        format!("{} kB", day.bytes.div_ceil(1000))
                    };
                    let label = if day.recording {
                        tf("compare.recording.today", &[("date", day.date.to_string()), ("size", size)])
                    } else {
                        format!("{} · {size}", day.date)
                    };
                    view! { <option value=day.name.clone()>{label}</option> }
                })
                .collect_view()
                .into_any(),
            Ok(_) => view! { <option value="" disabled=true>{t("compare.recording.none")}</option> }.into_any(),
            Err(_) => view! { <option value="" disabled=true>{t("compare.recording.unavailable")}</option> }.into_any(),
        })
    };
    let status = move |loaded: RwSignal<Option<Loaded>>, error: RwSignal<Option<String>>| {
        move || {
            if let Some(e) = error.get() {
                return view! { <p class="bad" role="alert">{e}</p> }.into_any();
            }
            match loaded.get() {
                Some(l) => {
                    let records = l.file.records.len();
                    let station = l.file.header.station().unwrap_or("—").to_string();
                    let elements = l.file.header.elements.join("");
                    let cadence = l
                        .cadence_s()
                        .map_or_else(String::new, |s| format!(" · {s} s"));
                    view! {
                        <p class="loaded">
                            <strong>{l.label.clone()}</strong>
                            <span class="muted">{format!(" · {station} · {elements} · {records}{cadence}")}</span>
                        </p>
                    }
                    .into_any()
                }
                None => view! { <p class="muted">{t("compare.nothing_chosen")}</p> }.into_any(),
            }
        }
    };

    view! {
        <section class="panel compare-side" id=side>
            <h2>{move || t(title_key)}</h2>
            <div class="compare-sources">
                <div class="source">
                    <h3>{move || t("compare.candidate")}</h3>
                    <label class="field">
                        <span>{move || t("compare.recording.label")}</span>
                        <select id=format!("{side}-recording") on:change=choose_recording>
                            <option value="" selected=true>{move || t("compare.recording.choose")}</option>
                            <Suspense fallback=|| ()>{recording_options}</Suspense>
                        </select>
                    </label>
                    <label class="file-button">
                        <span>{move || t("compare.upload_candidate")}</span>
                        <input type="file" id=format!("{side}-candidate-file") accept=".bin,.sec,.min,.txt,.iaga" on:change=upload_candidate />
                    </label>
                    {move || loading.get().then(|| view! { <p class="muted" role="status">{t("compare.converting")}</p> })}
                    {status(candidate, candidate_error)}
                </div>
                <div class="source">
                    <h3>{move || t("compare.reference")}</h3>
                    <label class="file-button">
                        <span>{move || t("compare.upload_reference")}</span>
                        <input type="file" id=format!("{side}-reference-file") accept=".sec,.min,.txt,.iaga" on:change=upload_reference />
                    </label>
                    {status(reference, reference_error)}
                </div>
            </div>
            {move || match (reference.get(), candidate.get()) {
                (Some(r), Some(c)) => Some(view! {
                    <PairingEditor side=side reference=elements(&r.file) candidate=elements(&c.file) pairs=pairs />
                    {(!c.converted).then(|| view! {
                        <label class="check">
                            <input type="checkbox" id=format!("{side}-any-station")
                                prop:checked=move || any_station.get()
                                on:change=move |ev| any_station.set(event_target_checked(&ev)) />
                            <span>{move || t("compare.any_station")}</span>
                        </label>
                    })}
                    <label class="check">
                        <input type="checkbox" id=format!("{side}-align-time")
                            prop:checked=move || align_time.get()
                            on:change=move |ev| align_time.set(event_target_checked(&ev)) />
                        <span>{move || t("compare.align_time")}</span>
                    </label>
                }),
                _ => None,
            }}
            {move || outcome.get().map(|result| match result {
                Ok(outcome) => view! {
                    <StatisticsTable side=side report=outcome.report.clone() />
                    <div class="pair-plot-list">
                        {outcome.plots.into_iter().map(|(name, code, samples)| view! {
                            <PairPlots side=side name=name code=code samples=samples />
                        }).collect_view()}
                    </div>
                }.into_any(),
                Err(e) => view! { <p class="bad" role="alert" id=format!("{side}-error")>{e}</p> }.into_any(),
            })}
        </section>
    }
}
