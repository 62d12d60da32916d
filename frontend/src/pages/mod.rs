//! One component per page of the navigation.

mod calibrate;
mod coefficients;
mod compare;
mod live;

use leptos::prelude::*;

pub use calibrate::Calibrate;
pub use coefficients::Coefficients;
pub use compare::Compare;
pub use live::Live;

/// Coefficient history across instruments and observatories.
#[component]
pub fn History() -> impl IntoView {
    view! { <Placeholder what="Coefficient history" /> }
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
