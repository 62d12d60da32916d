//! This server's observatory: where every coefficient set and session it records is said to
//! come from. Shown to everyone; an operator sets it (once, usually, when it was not given at
//! start with `--observatory`) or corrects it. The server checks the values and audits the
//! change; the form shows its words when it refuses.

use leptos::prelude::*;
use leptos::task::spawn_local;
use serde::Deserialize;
use taratura_shared::api::Observatory;

use crate::api::{Fetched, put_json};
use crate::i18n::{t, tf};
use crate::me::Me;

/// `GET /api/observatory`.
#[derive(Debug, Clone, Deserialize)]
struct ObservatoryAnswer {
    own: Option<Observatory>,
}

/// The observatory line, and the form that sets it.
#[component]
pub fn OwnObservatory() -> impl IntoView {
    let me = Me::use_context();
    let reload = RwSignal::new(0u32);
    let answer = Fetched::<ObservatoryAnswer>::new(move || {
        reload.track();
        "/api/observatory".into()
    });
    let editing = RwSignal::new(false);
    view! {
        <section class="own-observatory" id="own-observatory">
            <h3>{move || t("history.own.title")}</h3>
            {move || match answer.get() {
                None => view! { <p>{t("history.loading")}</p> }.into_any(),
                Some(Err(e)) => view! { <p class="bad" role="alert">{e}</p> }.into_any(),
                Some(Ok(ObservatoryAnswer { own })) => {
                    let line = match &own {
                        Some(o) => view! { <p class="own-line" id="own-observatory-line">{describe(o)}</p> }.into_any(),
                        None => view! { <p class="warn" id="own-observatory-line">{t("history.own.unset")}</p> }.into_any(),
                    };
                    let unset = own.is_none();
                    view! {
                        {line}
                        {move || (me.is_operator() && (unset || editing.get())).then(|| view! {
                            <ObservatoryForm current=own.clone()
                                done=Callback::new(move |()| { editing.set(false); reload.update(|n| *n += 1); }) />
                        })}
                        {move || (me.is_operator() && !unset && !editing.get()).then(|| view! {
                            <button id="own-observatory-change" on:click=move |_| editing.set(true)>
                                {t("history.own.change")}
                            </button>
                        })}
                    }.into_any()
                }
            }}
        </section>
    }
}

/// `LAQ — L'Aquila, 42.383° N 13.317° E, 682 m`.
fn describe(o: &Observatory) -> String {
    let mut text = format!("{} — {}", o.code, o.name);
    if let (Some(lat), Some(lon)) = (o.latitude, o.longitude) {
        let ns = if lat < 0.0 { "S" } else { "N" };
        let ew = if lon < 0.0 { "W" } else { "E" };
        text.push_str(&format!(", {:.3}° {ns} {:.3}° {ew}", lat.abs(), lon.abs()));
    }
    if let Some(elevation) = o.elevation_m {
        text.push_str(&format!(", {elevation:.0} m"));
    }
    text
}

/// The fields of an observatory, sent with `PUT /api/observatory`.
#[component]
fn ObservatoryForm(
    /// The values to start from (the current observatory, when correcting it).
    current: Option<Observatory>,
    /// Called once the server has taken the new values.
    done: Callback<()>,
) -> impl IntoView {
    let number = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    let code = RwSignal::new(current.as_ref().map(|o| o.code.clone()).unwrap_or_default());
    let name = RwSignal::new(current.as_ref().map(|o| o.name.clone()).unwrap_or_default());
    let latitude = RwSignal::new(number(current.as_ref().and_then(|o| o.latitude)));
    let longitude = RwSignal::new(number(current.as_ref().and_then(|o| o.longitude)));
    let elevation = RwSignal::new(number(current.as_ref().and_then(|o| o.elevation_m)));
    let error = RwSignal::new(None::<String>);
    let busy = RwSignal::new(false);
    let submit = move |ev: leptos::ev::SubmitEvent| {
        ev.prevent_default();
        let optional = |key: &str, text: String| -> Result<Option<f64>, String> {
            let text = text.trim().replace(',', ".");
            if text.is_empty() {
                return Ok(None);
            }
            text.parse::<f64>().map(Some).map_err(|_| {
                tf(
                    "history.own.not_a_number",
                    &[("field", t(key)), ("text", text.clone())],
                )
            })
        };
        let parsed = (|| {
            Ok::<_, String>(Observatory {
                code: code.get_untracked().trim().to_ascii_uppercase(),
                name: name.get_untracked().trim().to_string(),
                latitude: optional("history.own.latitude", latitude.get_untracked())?,
                longitude: optional("history.own.longitude", longitude.get_untracked())?,
                elevation_m: optional("history.own.elevation", elevation.get_untracked())?,
            })
        })();
        let observatory = match parsed {
            Ok(o) => o,
            Err(e) => {
                error.set(Some(e));
                return;
            }
        };
        busy.set(true);
        error.set(None);
        spawn_local(async move {
            let answer = put_json::<_, Observatory>("/api/observatory", &observatory).await;
            busy.set(false);
            match answer {
                Ok(_) => done.run(()),
                Err(e) => error.set(Some(e)),
            }
        });
    };
    let field =
        |id: &'static str, key: &'static str, value: RwSignal<String>, size: &'static str| {
            view! {
                <label class="field">
                    <span>{move || t(key)}</span>
                    <input id=id class=size prop:value=move || value.get()
                        on:input=move |ev| value.set(event_target_value(&ev)) />
                </label>
            }
        };
    view! {
        <form class="observatory-form" on:submit=submit>
            {field("observatory-code", "history.own.code", code, "short")}
            {field("observatory-name", "history.own.name", name, "long")}
            {field("observatory-latitude", "history.own.latitude", latitude, "number")}
            {field("observatory-longitude", "history.own.longitude", longitude, "number")}
            {field("observatory-elevation", "history.own.elevation", elevation, "number")}
            <button type="submit" id="observatory-save" disabled=move || busy.get()>
                {move || t("history.own.save")}
            </button>
            {move || error.get().map(|e| view! { <p class="bad" role="alert" id="observatory-error">{e}</p> })}
        </form>
    }
}
