//! The way to the shared archive: where this server pushes its history, how many records wait
//! in the outbox, and why the oldest is still waiting. Everybody sees it (a record that has not
//! reached the archive cannot be found from another observatory); refreshed every few seconds.

use std::time::Duration;

use leptos::prelude::*;
use taratura_shared::api::ArchiveStatus;

use crate::api::Fetched;
use crate::i18n::{t, tf};
use taratura_shared::time_text::format_utc;

/// How often the panel asks again.
const REFRESH: Duration = Duration::from_secs(3);

/// The outbox panel.
#[component]
pub fn ArchiveOutbox() -> impl IntoView {
    let tick = RwSignal::new(0u32);
    if let Ok(handle) = set_interval_with_handle(move || tick.update(|n| *n += 1), REFRESH) {
        on_cleanup(move || handle.clear());
    }
    let status = Fetched::<ArchiveStatus>::new(move || {
        tick.track();
        "/api/archive/status".into()
    });
    // The last answer stays shown while the next is on its way (no flicker every 3 s).
    let shown = RwSignal::new(None::<Result<ArchiveStatus, String>>);
    Effect::new(move |_| {
        if let Some(answer) = status.get() {
            shown.set(Some(answer));
        }
    });
    view! {
        <section class="archive-outbox" id="archive-outbox">
            <h3>{move || t("history.archive.title")}</h3>
            {move || match shown.get() {
                None => view! { <p>{t("history.loading")}</p> }.into_any(),
                Some(Err(e)) => view! { <p class="bad" role="alert">{e}</p> }.into_any(),
                Some(Ok(s)) if !s.configured => {
                    view! { <p id="archive-state">{t("history.archive.none")}</p> }.into_any()
                }
                Some(Ok(s)) => outbox_view(s).into_any(),
            }}
        </section>
    }
}

fn outbox_view(s: ArchiveStatus) -> impl IntoView {
    let url = s.url.clone().unwrap_or_default();
    let state = if s.pending == 0 {
        view! { <p class="ok" id="archive-state">{t("history.archive.all_delivered")}</p> }
            .into_any()
    } else {
        let waiting = tf(
            "history.archive.waiting",
            &[("count", s.pending.to_string())],
        );
        view! { <p class="warn" id="archive-state">{waiting}</p> }.into_any()
    };
    let time = |t: Option<chrono::DateTime<chrono::Utc>>| {
        t.map(|t| format!("{} UT", format_utc(&t, "%Y-%m-%d %H:%M:%S")))
            .unwrap_or_else(|| "—".into())
    };
    let retry = (s.pending > 0 && s.attempts > 0).then(|| {
        tf(
            "history.archive.retry",
            &[
                ("attempts", s.attempts.to_string()),
                ("time", time(s.next_attempt)),
            ],
        )
    });
    view! {
        <p class="archive-url">{t("history.archive.to")} " " <code id="archive-url">{url}</code></p>
        {state}
        <dl class="archive-facts">
            <dt>{t("history.archive.delivered")}</dt>
            <dd id="archive-delivered">{s.delivered.to_string()}</dd>
            <dt>{t("history.archive.last_delivery")}</dt>
            <dd>{time(s.last_delivery)}</dd>
        </dl>
        {s.last_error.filter(|_| s.pending > 0).map(|e| view! {
            <p class="bad archive-error" role="alert" id="archive-error">
                <strong>{t("history.archive.last_error")}</strong> " " {e}
            </p>
        })}
        {retry.map(|r| view! { <p class="archive-retry" id="archive-retry">{r}</p> })}
    }
}
