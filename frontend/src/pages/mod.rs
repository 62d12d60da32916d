//! One component per page of the navigation.

mod calibrate;
mod coefficients;
mod compare;
mod history;
mod live;

use leptos::prelude::*;

pub use calibrate::Calibrate;
pub use coefficients::Coefficients;
pub use compare::Compare;
pub use history::History;
pub use live::Live;

#[component]
pub fn NotFound() -> impl IntoView {
    view! { <section class="panel"><h2>"Page not found"</h2></section> }
}
