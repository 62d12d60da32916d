//! Part 3 for people: the candidate (the LEMI-025: a day the server recorded, or an uploaded
//! LemiBin or IAGA-2002 file) against the reference vector magnetometer (an uploaded IAGA-2002
//! file of any cadence), before and after the calibration side by side. The statistics are the
//! shared core's, computed here in the browser: the same code as `taratura iaga compare`.

mod load;
mod pairing;
mod plots;
mod side;
mod summary;
mod table;

use leptos::prelude::*;

use crate::i18n::t;
use side::ComparisonSide;
use summary::BeforeAfter;

#[component]
pub fn Compare() -> impl IntoView {
    let before = RwSignal::new(None);
    let after = RwSignal::new(None);
    view! {
        <section class="panel compare-intro">
            <h2>{move || t("compare.title")}</h2>
            <p class="muted">{move || t("compare.intro")}</p>
        </section>
        <BeforeAfter before=before after=after />
        <ComparisonSide side="before" title_key="compare.before" published=before />
        <ComparisonSide side="after" title_key="compare.after" published=after />
    }
}
