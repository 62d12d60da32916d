//! The Live page: the readings in large digits, the three components and the reference F over
//! a chosen span, and the instrument's state. The link banner above every page (see
//! `components::LinkBanner`) says when either link is broken.

mod bench;
mod field_plots;
mod format;
mod instrument_facts;
mod quantity;
mod readings;
mod reference_panel;
mod span;

use leptos::prelude::*;

use crate::components::HealthPanel;
use crate::i18n::t;
use field_plots::FieldPlots;
use instrument_facts::InstrumentFacts;
use quantity::{Quantity, QuantityPicker};
use readings::CurrentReadings;
use reference_panel::ReferencePanel;
use span::{Span, SpanPicker};

#[component]
pub fn Live() -> impl IntoView {
    let span = RwSignal::new(Span::OneMinute);
    let quantity = RwSignal::new(Quantity::Variation);
    bench::install_if_asked();
    view! {
        <div class="live-page">
            <CurrentReadings />
            <div class="live-columns">
                <section class="panel" id="charts">
                    <div class="chart-toolbar">
                        <h2>{move || t("live.plots.title")}</h2>
                        <SpanPicker span=span />
                        <QuantityPicker quantity=quantity />
                    </div>
                    <FieldPlots span=span quantity=quantity />
                    <p class="muted note">{move || t("live.plots.note")}</p>
                </section>
                <div class="live-side">
                    <ReferencePanel span=span />
                    <InstrumentFacts />
                </div>
            </div>
            <HealthPanel />
        </div>
    }
}
