//! The time span the live plots show, and the buttons that choose it.

use leptos::prelude::*;

use crate::i18n::t;

/// A span of the live plots, ending at the newest sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Span {
    OneMinute,
    TenMinutes,
    OneHour,
    SixHours,
    OneDay,
}

impl Span {
    pub const ALL: [Span; 5] = [
        Span::OneMinute,
        Span::TenMinutes,
        Span::OneHour,
        Span::SixHours,
        Span::OneDay,
    ];

    pub const fn millis(self) -> i64 {
        match self {
            Span::OneMinute => 60_000,
            Span::TenMinutes => 600_000,
            Span::OneHour => 3_600_000,
            Span::SixHours => 6 * 3_600_000,
            Span::OneDay => 24 * 3_600_000,
        }
    }

    pub const fn key(self) -> &'static str {
        match self {
            Span::OneMinute => "live.span.1min",
            Span::TenMinutes => "live.span.10min",
            Span::OneHour => "live.span.1h",
            Span::SixHours => "live.span.6h",
            Span::OneDay => "live.span.24h",
        }
    }

    /// A stable name for element ids and the bench hook.
    pub const fn id(self) -> &'static str {
        match self {
            Span::OneMinute => "1min",
            Span::TenMinutes => "10min",
            Span::OneHour => "1h",
            Span::SixHours => "6h",
            Span::OneDay => "24h",
        }
    }

    /// Time labels: seconds matter up to ten minutes, not beyond.
    pub const fn label_format(self) -> &'static str {
        match self {
            Span::OneMinute | Span::TenMinutes => "%H:%M:%S",
            _ => "%H:%M",
        }
    }
}

/// One button per span; the chosen one is pressed.
#[component]
pub fn SpanPicker(span: RwSignal<Span>) -> impl IntoView {
    view! {
        <div class="span-picker" role="group" aria-label=move || t("live.span.label")>
            <span class="muted">{move || t("live.span.label")}</span>
            {Span::ALL
                .into_iter()
                .map(|s| view! {
                    <button
                        id=format!("span-{}", s.id())
                        class:pressed=move || span.get() == s
                        aria-pressed=move || (span.get() == s).to_string()
                        on:click=move |_| span.set(s)
                    >
                        {move || t(s.key())}
                    </button>
                })
                .collect_view()}
        </div>
    }
}
