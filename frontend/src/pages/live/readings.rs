//! The current reading of each axis in large digits, to 0.01 nT: what the operator reads
//! across the room while nulling an axis.

use leptos::prelude::*;
use taratura_shared::Axis;

use super::format::{nt, nt_signed, ut_tenths};
use crate::i18n::{t, tf};
use crate::live::LiveFeed;

#[component]
pub fn CurrentReadings() -> impl IntoView {
    let feed = LiveFeed::use_context();
    let newest = move || {
        feed.last_frame
            .with(|f| f.as_ref().and_then(|f| f.samples.last().copied()))
    };
    let magnitude = move || newest().map(|s| s.field_nt.iter().map(|b| b * b).sum::<f64>().sqrt());
    view! {
        <section class="panel" id="live-readings">
            <h2>
                {move || t("live.readings.title")}
                <span class="muted when" id="reading-time">
                    {move || match newest() {
                        Some(s) => tf("live.readings.at", &[("time", ut_tenths(s.time)), ("ut", t("common.ut"))]),
                        None => t("live.readings.none"),
                    }}
                </span>
            </h2>
            <div class="readings">
                {Axis::ALL
                    .into_iter()
                    .map(|axis| {
                        let lower = axis.name().to_lowercase();
                        view! {
                            <div class=format!("reading-card axis-{lower}")>
                                <div class="reading-label">
                                    <span class=format!("axis-tag axis-{lower}")>{axis.name()}</span>
                                    " " {move || t("live.quantity.variation")}
                                </div>
                                <div class="big-number" id=format!("reading-{lower}")>
                                    {move || newest().map(|s| nt_signed(s.variation_nt[axis.index()])).unwrap_or_else(|| "—".into())}
                                    <span class="unit">" nT"</span>
                                </div>
                                <div class="reading-sub" id=format!("field-{lower}")>
                                    {move || t("live.quantity.field")} ": "
                                    {move || newest().map(|s| format!("{} nT", nt_signed(s.field_nt[axis.index()]))).unwrap_or_else(|| "—".into())}
                                </div>
                            </div>
                        }
                    })
                    .collect_view()}
                <div class="reading-card magnitude">
                    <div class="reading-label">{move || t("live.readings.magnitude")}</div>
                    <div class="big-number" id="reading-magnitude">
                        {move || magnitude().map(nt).unwrap_or_else(|| "—".into())}
                        <span class="unit">" nT"</span>
                    </div>
                    <div class="reading-sub">{move || t("live.readings.magnitude_note")}</div>
                </div>
            </div>
        </section>
    }
}
