//! One component per page of the navigation.

mod calibrate;

use leptos::prelude::*;

use taratura_shared::Axis;

pub use calibrate::Calibrate;

use crate::components::{HealthPanel, StatusPanel, VariationChart};

/// Live data from the instrument: its state and a plot per axis.
#[component]
pub fn Live() -> impl IntoView {
    view! {
        <StatusPanel />
        <section class="panel" id="charts">
            <h2>"Variation, last minute"</h2>
            {Axis::ALL.into_iter().map(|axis| view! { <VariationChart axis=axis /> }).collect_view()}
        </section>
        <HealthPanel />
    }
}

/// The instrument's coefficients and `.def` files.
#[component]
pub fn Coefficients() -> impl IntoView {
    view! { <Placeholder what="Coefficients" /> }
}

/// Coefficient history across instruments and observatories.
#[component]
pub fn History() -> impl IntoView {
    view! { <Placeholder what="Coefficient history" /> }
}

/// Part 3: comparison against a reference vector magnetometer.
#[component]
pub fn Compare() -> impl IntoView {
    view! { <Placeholder what="Comparison with a reference magnetometer" /> }
}

#[component]
pub fn NotFound() -> impl IntoView {
    view! { <section class="panel"><h2>"Page not found"</h2></section> }
}

/// A page whose feature has not been built yet says so plainly.
#[component]
fn Placeholder(
    /// What the page will show.
    what: &'static str,
) -> impl IntoView {
    view! {
        <section class="panel">
            <h2>{what}</h2>
            <p class="muted">"Not available in this version yet."</p>
        </section>
    }
}
