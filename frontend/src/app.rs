//! The app shell: title, navigation between the pages, and the router.

use leptos::prelude::*;
use leptos_router::components::{A, Route, Router, Routes};
use leptos_router::path;

use crate::components::{ControlBar, LanguageSwitch, LinkBanner, UserBar};
use crate::live::LiveFeed;
use crate::pages::{Calibrate, Coefficients, Compare, History, Live, NotFound};

/// The pages, in the order of the navigation bar.
const PAGES: [(&str, &str); 5] = [
    ("/", "nav.live"),
    ("/calibrate", "nav.calibrate"),
    ("/coefficients", "nav.coefficients"),
    ("/history", "nav.history"),
    ("/compare", "nav.compare"),
];

#[component]
pub fn App() -> impl IntoView {
    crate::i18n::provide_language();
    LiveFeed::provide();
    crate::me::Me::provide();
    view! {
        <Router>
            <header class="topbar">
                <h1>"Taratura"</h1>
                <nav class="pages">
                    {PAGES
                        .into_iter()
                        .map(|(href, key)| view! { <A href=href exact=true>{move || crate::i18n::t(key)}</A> })
                        .collect_view()}
                </nav>
                <ControlBar />
                <LanguageSwitch />
                <UserBar />
            </header>
            <LinkBanner />
            <main>
                <Routes fallback=NotFound>
                    <Route path=path!("/") view=Live />
                    <Route path=path!("/calibrate") view=Calibrate />
                    <Route path=path!("/coefficients") view=Coefficients />
                    <Route path=path!("/history") view=History />
                    <Route path=path!("/compare") view=Compare />
                </Routes>
            </main>
        </Router>
    }
}
