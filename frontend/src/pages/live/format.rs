//! Numbers and times as the Live page shows them.

use chrono::{DateTime, Utc};
use taratura_shared::time_text::format_utc;

/// nT with 0.01 nT resolution, signed, thousands grouped by a narrow space so five-digit
/// fields read at a glance: `+20 123.45`.
pub fn nt_signed(value: f64) -> String {
    let text = format!("{value:+.2}");
    group_thousands(&text)
}

/// nT with 0.01 nT resolution, unsigned when positive: `46 512.30`.
pub fn nt(value: f64) -> String {
    group_thousands(&format!("{value:.2}"))
}

fn group_thousands(text: &str) -> String {
    let (sign, rest) = match text.strip_prefix(['+', '-']) {
        Some(rest) => (&text[..1], rest),
        None => ("", text),
    };
    let (int, frac) = rest.split_once('.').unwrap_or((rest, ""));
    let digits: Vec<char> = int.chars().collect();
    let mut grouped = String::with_capacity(text.len() + 4);
    for (i, c) in digits.iter().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            grouped.push('\u{202f}');
        }
        grouped.push(*c);
    }
    if frac.is_empty() {
        format!("{sign}{grouped}")
    } else {
        format!("{sign}{grouped}.{frac}")
    }
}

/// A time of day in UT to the tenth of a second (the sample spacing): `10:32:05.3`.
pub fn ut_tenths(time: DateTime<Utc>) -> String {
    // chrono's `%.f` has no one-digit form; an unknown specifier would fail the formatting.
    format!(
        "{}.{}",
        format_utc(&time, "%H:%M:%S"),
        time.timestamp_subsec_millis() / 100
    )
}

/// A date and time in UT to the second: `2026-12-12 10:32:05`.
pub fn ut_seconds(time: DateTime<Utc>) -> String {
    format_utc(&time, "%Y-%m-%d %H:%M:%S")
}
