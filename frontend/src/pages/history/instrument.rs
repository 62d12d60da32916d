//! One instrument's history: its coefficient sets and calibration sessions on one timeline,
//! oldest first; the K1 and K2 trends; the difference between two sets chosen in the list.

use leptos::prelude::*;
use taratura_shared::api::{
    CalibrationStatus, CalibrationSummary, CoefficientSetKind, CoefficientSetView, RecordSource,
};

use super::set_diff::SetDifference;
use super::trend::TrendPlots;
use crate::api::Fetched;
use crate::i18n::{t, tf};
use crate::pages::coefficients::download_def;
use taratura_shared::time_text::format_utc;

/// The timeline, the trends and the set comparison of instrument `serial`.
#[component]
pub fn InstrumentHistory(
    /// The serial number of the instrument shown.
    serial: u32,
    /// The session whose record is open below, highlighted.
    selected_session: Memo<Option<i64>>,
    /// Opens a session's record.
    open: Callback<(Option<u32>, Option<i64>)>,
) -> impl IntoView {
    let sets = Fetched::<Vec<CoefficientSetView>>::new(move || {
        format!("/api/instruments/{serial}/coefficients")
    });
    let sessions = Fetched::<Vec<CalibrationSummary>>::new(move || {
        format!("/api/instruments/{serial}/calibrations")
    });
    // The two sets compared: A and B, by id.
    let chosen_a = RwSignal::new(None::<String>);
    let chosen_b = RwSignal::new(None::<String>);
    let export_error = RwSignal::new(None::<String>);
    // Two sets to compare by default, once the sets are in: the first and the last. (An
    // effect, not a write inside the view's render: that would re-render what it renders.)
    Effect::new(move |_| {
        if let Some(Ok(sets)) = sets.get()
            && chosen_a.get_untracked().is_none()
            && sets.len() >= 2
        {
            chosen_a.set(sets.first().map(|s| s.id.clone()));
            chosen_b.set(sets.last().map(|s| s.id.clone()));
        }
    });

    let content = move || {
        let sets = match sets.get() {
            None => return view! { <p class="muted">{t("history.loading")}</p> }.into_any(),
            Some(Err(e)) => {
                return view! { <p class="bad" role="alert">{tf("history.error.sets", &[("reason", e)])}</p> }
                    .into_any();
            }
            Some(Ok(sets)) => sets,
        };
        let sessions = match sessions.get() {
            Some(Ok(s)) => s,
            _ => Vec::new(),
        };
        let timeline = timeline(&sets, &sessions);
        let sets_for_diff = sets.clone();
        let pair = Memo::new(move |_| {
            let find = |id: Option<String>| {
                id.and_then(|id| sets_for_diff.iter().find(|s| s.id == id).cloned())
            };
            match (find(chosen_a.get()), find(chosen_b.get())) {
                (Some(a), Some(b)) => Some((a, b)),
                _ => None,
            }
        });
        view! {
            <TrendPlots sets=sets.clone() />
            <div class="table-scroll">
                <table class="history-timeline" id="history-timeline">
                    <thead><tr>
                        <th scope="col">{t("history.col.time")}</th>
                        <th scope="col">{t("history.col.what")}</th>
                        <th scope="col">{t("history.col.observatory")}</th>
                        <th scope="col">{t("history.col.user")}</th>
                        <th scope="col" class="k1-values">"K1x · K1y · K1z"</th>
                        <th scope="col" title=move || t("history.compare_hint")>"A"</th>
                        <th scope="col" title=move || t("history.compare_hint")>"B"</th>
                        <th></th>
                    </tr></thead>
                    <tbody>
                        {timeline.into_iter().map(|row| match row {
                            Row::Set(set) => {
                                let id = set.id.clone();
                                let (id_a, id_b) = (id.clone(), id.clone());
                                let file = format!(
                                    "LEMI025_{serial}_{}.def",
                                    format_utc(&set.time, "%Y%m%dT%H%M%S")
                                );
                                let coefficients = set.coefficients;
                                view! {
                                    <tr class="set" data-kind=set.kind.as_str() data-set=id.clone()>
                                        <td>{format_utc(&set.time, "%Y-%m-%d %H:%M")}</td>
                                        <td>{kind_text(set.kind)}{set.note.clone().map(|n| format!(" · {n}"))}
                                            {set.session.map(|s| format!(" · {}", tf("history.session_n", &[("id", s.to_string())])))}</td>
                                        <td>{set.observatory.clone().unwrap_or_else(|| "—".into())}</td>
                                        <td>{set.user.clone()}</td>
                                        <td class="num k1-values">{format!("{:.6} · {:.6} · {:.6}",
                                            set.coefficients.k1x, set.coefficients.k1y, set.coefficients.k1z)}</td>
                                        <td><input type="radio" name="set-a" class="choose-a"
                                            prop:checked=move || chosen_a.get().as_deref() == Some(id_a.as_str())
                                            on:change={let id = id.clone(); move |_| chosen_a.set(Some(id.clone()))} /></td>
                                        <td><input type="radio" name="set-b" class="choose-b"
                                            prop:checked=move || chosen_b.get().as_deref() == Some(id_b.as_str())
                                            on:change={let id = id.clone(); move |_| chosen_b.set(Some(id.clone()))} /></td>
                                        <td><button type="button" class="export-def" on:click=move |_| {
                                            export_error.set(download_def(&coefficients, &file).err());
                                        }>{t("history.export_def")}</button></td>
                                    </tr>
                                }.into_any()
                            }
                            Row::Session(s) => {
                                let id = s.id;
                                let is_open = move || selected_session.get() == Some(id);
                                view! {
                                    <tr class="session" data-session=id.to_string() class:selected=is_open>
                                        <td>{format_utc(&s.started, "%Y-%m-%d %H:%M")}</td>
                                        <td colspan="3">{tf("history.session_line", &[
                                            ("id", id.to_string()),
                                            ("status", status_text(s.status)),
                                            ("operator", s.operator.clone()),
                                            ("observatory", s.observatory.clone().unwrap_or_else(|| "—".into())),
                                        ])}</td>
                                        <td class="k1-values"></td><td></td><td></td>
                                        <td>{match (s.source, s.uuid.clone()) {
                                            // Run elsewhere: its number is that observatory's, so it
                                            // opens by UUID, from the archive (certificate, JSON).
                                            (RecordSource::Archive, Some(uuid)) => view! {
                                                <a class="button archived-certificate" target="_blank"
                                                    href=format!("/api/calibrations/archived/{uuid}/certificate")>
                                                    {t("history.certificate_short")}</a>
                                                " "
                                                <a class="button archived-export"
                                                    href=format!("/api/calibrations/archived/{uuid}/export")
                                                    download=format!("session-{uuid}.json")>
                                                    {t("history.json_short")}</a>
                                            }.into_any(),
                                            _ => view! {
                                                <button type="button" class="open-session"
                                                    on:click=move |_| open.run((Some(serial), Some(id)))>
                                                    {t("history.open_session")}</button>
                                            }.into_any(),
                                        }}</td>
                                    </tr>
                                }.into_any()
                            }
                        }).collect_view()}
                    </tbody>
                </table>
            </div>
            {move || export_error.get().map(|e| view! { <p class="bad" role="alert">{e}</p> })}
            {move || pair.get().map(|(a, b)| view! { <SetDifference a=a b=b /> })}
        }
        .into_any()
    };
    view! {
        <section class="panel history-instrument" id="history-instrument" data-serial=serial.to_string()>
            <h2>{move || tf("history.instrument_title", &[("serial", serial.to_string())])}</h2>
            <Suspense fallback=move || view! { <p class="muted">{t("history.loading")}</p> }>
                {content}
            </Suspense>
        </section>
    }
}

/// A line of the timeline.
enum Row {
    Set(CoefficientSetView),
    Session(CalibrationSummary),
}

/// Sets and sessions in time order (a session before the sets it wrote).
fn timeline(sets: &[CoefficientSetView], sessions: &[CalibrationSummary]) -> Vec<Row> {
    let mut rows: Vec<(chrono::DateTime<chrono::Utc>, u8, Row)> = sets
        .iter()
        .map(|s| (s.time, 1, Row::Set(s.clone())))
        .chain(
            sessions
                .iter()
                .map(|s| (s.started, 0, Row::Session(s.clone()))),
        )
        .collect();
    rows.sort_by_key(|(time, order, _)| (*time, *order));
    rows.into_iter().map(|(_, _, row)| row).collect()
}

fn kind_text(kind: CoefficientSetKind) -> String {
    t(match kind {
        CoefficientSetKind::Read => "history.kind.read",
        CoefficientSetKind::Import => "history.kind.import",
        CoefficientSetKind::Calibration => "history.kind.calibration",
        CoefficientSetKind::Restore => "history.kind.restore",
    })
}

fn status_text(status: CalibrationStatus) -> String {
    t(match status {
        CalibrationStatus::Active => "history.status.active",
        CalibrationStatus::Done => "history.status.done",
        CalibrationStatus::Aborted => "history.status.aborted",
    })
}
