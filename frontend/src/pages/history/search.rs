//! Finding an instrument: by serial number, station, observatory and the dates it was seen.

use leptos::prelude::*;
use taratura_shared::api::{InstrumentSummary, RecordSource};

use crate::api::Fetched;
use crate::i18n::{t, tf};
use taratura_shared::time_text::format_utc;

/// The search form and the instruments found.
#[component]
pub fn InstrumentSearch(
    /// The serial number shown below, highlighted in the list.
    selected: Memo<Option<u32>>,
    /// Opens an instrument (and no session).
    open: Callback<(Option<u32>, Option<i64>)>,
) -> impl IntoView {
    let serial = RwSignal::new(String::new());
    let station = RwSignal::new(String::new());
    let observatory = RwSignal::new(String::new());
    let from = RwSignal::new(String::new());
    let to = RwSignal::new(String::new());
    // The query last sent; the list follows it.
    let query = RwSignal::new(String::new());
    let found =
        Fetched::<Vec<InstrumentSummary>>::new(move || format!("/api/instruments{}", query.get()));
    let search = move |ev: leptos::ev::SubmitEvent| {
        ev.prevent_default();
        let mut parts = Vec::new();
        for (key, value) in [
            ("serial", serial.get_untracked()),
            ("station", station.get_untracked()),
            ("observatory", observatory.get_untracked()),
            ("from", from.get_untracked()),
            ("to", to.get_untracked()),
        ] {
            let value = value.trim().to_string();
            if !value.is_empty() {
                parts.push(format!(
                    "{key}={}",
                    String::from(js_sys::encode_uri_component(&value))
                ));
            }
        }
        query.set(if parts.is_empty() {
            String::new()
        } else {
            format!("?{}", parts.join("&"))
        });
    };
    let field =
        |id: &'static str, key: &'static str, value: RwSignal<String>, kind: &'static str| {
            view! {
                <label class="field">
                    <span>{move || t(key)}</span>
                    <input id=id type=kind prop:value=move || value.get()
                        on:input=move |ev| value.set(event_target_value(&ev)) />
                </label>
            }
        };
    let rows = move || {
        found.get().map(|answer| match answer {
            Ok(list) if list.is_empty() => {
                view! { <p class="muted" id="history-none">{t("history.none_found")}</p> }
                    .into_any()
            }
            Ok(list) => view! {
                <table class="history-instruments" id="history-instruments">
                    <thead><tr>
                        <th scope="col">{t("history.col.instrument")}</th>
                        <th scope="col">{t("history.col.station")}</th>
                        <th scope="col">{t("history.col.observatory")}</th>
                        <th scope="col">{t("history.col.first_seen")}</th>
                        <th scope="col">{t("history.col.last_seen")}</th>
                        <th scope="col">{t("history.col.source")}</th>
                        <th></th>
                    </tr></thead>
                    <tbody>
                        {list.into_iter().map(|i| {
                            let serial = i.serial_number;
                            let is_selected = move || selected.get() == Some(serial);
                            view! {
                                <tr data-serial=serial.to_string() class:selected=is_selected>
                                    <td>{format!("{} #{}", i.model, serial)}</td>
                                    <td>{i.station.map_or("—".to_string(), |s| s.to_string())}</td>
                                    <td>{i.observatory.clone().unwrap_or_else(|| "—".into())}</td>
                                    <td>{format_utc(&i.first_seen, "%Y-%m-%d")}</td>
                                    <td>{format_utc(&i.last_seen, "%Y-%m-%d")}</td>
                                    <td>{match i.source {
                                        RecordSource::Local => t("history.source.local"),
                                        RecordSource::Archive => t("history.source.archive"),
                                    }}</td>
                                    <td><button type="button" class="open-instrument"
                                        on:click=move |_| open.run((Some(serial), None))>
                                        {t("history.open")}</button></td>
                                </tr>
                            }
                        }).collect_view()}
                    </tbody>
                </table>
            }
            .into_any(),
            Err(e) => view! {
                <p class="bad" role="alert">{tf("history.error.search", &[("reason", e)])}</p>
            }
            .into_any(),
        })
    };
    view! {
        <section class="panel history-search">
            <h2>{move || t("history.title")}</h2>
            <form class="search-form" id="history-search" on:submit=search>
                {field("history-serial", "history.serial", serial, "text")}
                {field("history-station", "history.station", station, "text")}
                {field("history-observatory", "history.observatory", observatory, "text")}
                {field("history-from", "history.from", from, "date")}
                {field("history-to", "history.to", to, "date")}
                <button type="submit" id="history-find">{move || t("history.find")}</button>
            </form>
            <Suspense fallback=move || view! { <p class="muted">{t("history.loading")}</p> }>
                {rows}
            </Suspense>
        </section>
    }
}
