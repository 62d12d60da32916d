//! The server's health next to the same check value computed here in WASM by the shared core:
//! if they agree, browser and server run the same calibration math.

use leptos::prelude::*;
use taratura_shared::api::{Health, k1_check_value};

use crate::api::Fetched;

/// Shows `/api/health` and the browser-side K1 check value. No props.
#[component]
pub fn HealthPanel() -> impl IntoView {
    let health = Fetched::<Health>::new(|| "/api/health".into());
    let wasm_k1 = k1_check_value();

    view! {
        <section class="panel" id="health">
            <h2>"System"</h2>
            <dl class="facts">
                <dt>"Calibration core in this browser (WASM)"</dt>
                <dd>"v" {taratura_shared::VERSION}</dd>
                <dt>"K1 check value computed in WASM"</dt>
                <dd id="wasm-k1">{format_k1(wasm_k1)}</dd>
                <Suspense fallback=|| view! { <dt>"Server"</dt><dd class="muted">"connecting…"</dd> }>
                    {move || Suspend::new(async move {
                        match health.answer().await {
                            Ok(h) => {
                                let agree = h.k1_check_nt_per_code.to_bits() == wasm_k1.to_bits();
                                view! {
                                    <dt>"Server"</dt>
                                    <dd id="server-status" class="ok">{h.status.clone()} " · v" {h.server_version.clone()}</dd>
                                    <dt>"K1 check value computed on the server"</dt>
                                    <dd id="server-k1">{format_k1(h.k1_check_nt_per_code)}</dd>
                                    <dt>"Same math on both sides"</dt>
                                    <dd id="math-agreement" class=if agree { "ok" } else { "bad" }>
                                        {if agree { "yes, bit for bit" } else { "NO: the browser and the server disagree" }}
                                    </dd>
                                }
                                .into_any()
                            }
                            Err(message) => view! {
                                <dt>"Server"</dt>
                                <dd id="server-status" class="bad">{message}</dd>
                            }
                            .into_any(),
                        }
                    })}
                </Suspense>
            </dl>
        </section>
    }
}

fn format_k1(k1: f64) -> String {
    format!("{k1:.12} nT/code")
}
