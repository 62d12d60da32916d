//! Taratura's browser app: guides the operator, shows live data, coefficients and history.

mod api;
mod app;
mod chart;
mod components;
mod i18n;
mod live;
mod me;
mod pages;

fn main() {
    console_error_panic_hook::set_once();
    // The first view is drawn in its language: its texts first (one round trip to the server).
    // wasm-bindgen's executor: Leptos' own is set up by the mount below.
    wasm_bindgen_futures::spawn_local(async {
        i18n::load_for_start().await;
        leptos::mount::mount_to_body(app::App);
        // For the figures (tests/src/bin/ui_bench.rs): when the app's first view is in the page.
        if let Some(performance) = web_sys::window().and_then(|w| w.performance()) {
            let _ = performance.mark("taratura-mounted");
        }
    });
}
