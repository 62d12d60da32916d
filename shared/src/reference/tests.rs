//! Reference lines: literal examples of each layout, rejections, midnight, round trips.

use chrono::{DateTime, NaiveDate, NaiveTime, Utc};
use proptest::prelude::*;

use super::*;

fn time_of_day(h: u32, m: u32, s: u32, milli: u32) -> NaiveTime {
    NaiveTime::from_hms_milli_opt(h, m, s, milli).expect("valid time")
}

fn utc(y: i32, mo: u32, d: u32, h: u32, mi: u32, s: u32, milli: u32) -> DateTime<Utc> {
    NaiveDate::from_ymd_opt(y, mo, d)
        .and_then(|date| date.and_hms_milli_opt(h, mi, s, milli))
        .expect("valid date and time")
        .and_utc()
}

#[test]
fn gsm90_older_firmware_line() {
    let line = parse_reference_line("05-21-2026 143015  47513.27 99\r\n").expect("valid");
    assert_eq!(
        line,
        ReferenceLine {
            time: ReferenceTime::Utc(utc(2026, 5, 21, 14, 30, 15, 0)),
            f_nt: 47_513.27,
            quality: Some(99),
            gradient: None,
        }
    );
    assert_eq!(line.layout(), LineLayout::Dated);
    assert_eq!(line.likely_instrument(), ReferenceInstrument::Gsm90);
    // A dated line needs no receiving date.
    let received = utc(2030, 1, 1, 0, 0, 0, 0);
    assert_eq!(line.time.resolve(received), utc(2026, 5, 21, 14, 30, 15, 0));
}

#[test]
fn gsm90_v7_line() {
    let line = parse_reference_line("143015.0 47513.27 99").expect("valid");
    assert_eq!(
        line,
        ReferenceLine {
            time: ReferenceTime::TimeOfDay(time_of_day(14, 30, 15, 0)),
            f_nt: 47_513.27,
            quality: Some(99),
            gradient: None,
        }
    );
    assert_eq!(line.likely_instrument(), ReferenceInstrument::Gsm90);
    let date = NaiveDate::from_ymd_opt(2026, 5, 21).expect("date");
    assert_eq!(line.time.on_date(date), utc(2026, 5, 21, 14, 30, 15, 0));
}

#[test]
fn gsm19_lines_with_quality_gradient_or_nothing() {
    let with_quality = parse_reference_line("\t000001.5   52397.33  07 ").expect("valid");
    assert_eq!(
        with_quality.time,
        ReferenceTime::TimeOfDay(time_of_day(0, 0, 1, 500))
    );
    assert_eq!(with_quality.f_nt, 52_397.33);
    assert_eq!(with_quality.quality, Some(7));
    assert_eq!(with_quality.gradient, None);

    let with_gradient = parse_reference_line("235959.9 52397.33 -0.42").expect("valid");
    assert_eq!(with_gradient.quality, None);
    assert_eq!(with_gradient.gradient, Some(-0.42));
    assert_eq!(
        with_gradient.likely_instrument(),
        ReferenceInstrument::Gsm19
    );

    let field_only = parse_reference_line("120000.0 52397").expect("valid");
    assert_eq!(field_only.f_nt, 52_397.0);
    assert_eq!((field_only.quality, field_only.gradient), (None, None));
    assert_eq!(field_only.likely_instrument(), ReferenceInstrument::Gsm19);
}

#[test]
fn fractions_of_a_second_up_to_nanoseconds() {
    let line = parse_reference_line("101010.123456789 47000.00 99").expect("valid");
    let expected = NaiveTime::from_hms_nano_opt(10, 10, 10, 123_456_789).expect("time");
    assert_eq!(line.time, ReferenceTime::TimeOfDay(expected));
    assert_eq!(
        parse_reference_line("101010.1234567891 47000.00 99"),
        Err(ReferenceLineError::BadTime("101010.1234567891".into()))
    );
}

#[test]
fn garbage_is_rejected_naming_the_field() {
    use ReferenceLineError as E;
    let cases: &[(&str, ReferenceLineError)] = &[
        ("", E::Empty),
        ("   \r", E::Empty),
        (
            "hello",
            E::WrongFieldCount {
                layout: "time-of-day",
                found: 1,
                expected: "2 or 3",
            },
        ),
        (
            "143015.0 47513.27 99 12",
            E::WrongFieldCount {
                layout: "time-of-day",
                found: 4,
                expected: "2 or 3",
            },
        ),
        (
            "05-21-2026 143015",
            E::WrongFieldCount {
                layout: "dated",
                found: 2,
                expected: "3 or 4",
            },
        ),
        ("abcdef 47513.27 99", E::BadTime("abcdef".into())),
        ("14301.0 47513.27 99", E::BadTime("14301.0".into())),
        ("143015. 47513.27 99", E::BadTime("143015.".into())),
        ("143015.x 47513.27 99", E::BadTime("143015.x".into())),
        ("05-21-26 143015 47513.27 99", E::BadDate("05-21-26".into())),
        (
            "2026-05-21 143015 47513.27",
            E::BadDate("2026-05-21".into()),
        ),
        (
            "02-30-2026 143015 47513.27 99",
            E::BadDate("02-30-2026".into()),
        ),
        (
            "13-01-2026 143015 47513.27 99",
            E::BadDate("13-01-2026".into()),
        ),
        ("143015.0 4751x.27 99", E::BadField("4751x.27".into())),
        ("143015.0 -47513.27 99", E::BadField("-47513.27".into())),
        ("143015.0 4.7e4 99", E::BadField("4.7e4".into())),
        ("143015.0 inf 99", E::BadField("inf".into())),
        ("143015.0 NaN 99", E::BadField("NaN".into())),
        ("143015.0 47.513.27 99", E::BadField("47.513.27".into())),
        ("143015.0 47513.27 9a", E::BadQualityOrGradient("9a".into())),
        (
            "143015.0 47513.27 --1",
            E::BadQualityOrGradient("--1".into()),
        ),
        ("143015.0 47513.27 70000", E::BadQuality("70000".into())),
        ("05-21-2026 143015  47513.27 -1", E::BadQuality("-1".into())),
    ];
    for (line, expected) in cases {
        assert_eq!(
            parse_reference_line(line).as_ref(),
            Err(expected),
            "{line:?}"
        );
    }
}

#[test]
fn out_of_range_times_are_rejected() {
    for time in ["240000.0", "236000.0", "235960.0", "995959.9"] {
        let line = format!("{time} 47513.27 99");
        assert_eq!(
            parse_reference_line(&line),
            Err(ReferenceLineError::TimeOutOfRange(time.into())),
            "{line}"
        );
    }
    assert_eq!(
        parse_reference_line("05-21-2026 246015  47513.27 99"),
        Err(ReferenceLineError::TimeOutOfRange("246015".into()))
    );
    // The last valid time of day.
    let line = parse_reference_line("235959.999999999 47513.27 99").expect("valid");
    let last = NaiveTime::from_hms_nano_opt(23, 59, 59, 999_999_999).expect("time");
    assert_eq!(line.time, ReferenceTime::TimeOfDay(last));
}

#[test]
fn implausible_fields_are_rejected_and_the_limits_accepted() {
    for (text, value) in [
        ("14999.99", 14_999.99),
        ("120000.01", 120_000.01),
        ("0", 0.0),
    ] {
        assert_eq!(
            parse_reference_line(&format!("120000.0 {text} 99")),
            Err(ReferenceLineError::FieldOutOfRange(value)),
            "{text}"
        );
    }
    for (text, value) in [("15000.00", F_MIN_NT), ("120000", F_MAX_NT)] {
        let line = parse_reference_line(&format!("120000.0 {text} 99")).expect("at a limit");
        assert_eq!(line.f_nt, value);
    }
}

#[test]
fn errors_say_what_is_wrong() {
    let err = parse_reference_line("143015.0 4751x.27 99").expect_err("bad F");
    assert_eq!(
        err.to_string(),
        "total field \"4751x.27\" is not a number: expected digits with an optional decimal point"
    );
    let err = parse_reference_line("143015.0 12.5 99").expect_err("implausible F");
    assert_eq!(
        err.to_string(),
        "total field 12.5 nT is outside the plausible range 15000-120000 nT"
    );
}

#[test]
fn the_configured_instrument_rejects_what_it_never_sends() {
    let gradient = "120000.0 47513.27 0.25";
    assert_eq!(
        parse_reference_line_from(gradient, ReferenceInstrument::Gsm90),
        Err(ReferenceLineError::NotFromInstrument {
            instrument: ReferenceInstrument::Gsm90,
            what: "a gradient"
        })
    );
    assert!(parse_reference_line_from(gradient, ReferenceInstrument::Gsm19).is_ok());
    let dated = "05-21-2026 143015  47513.27 99";
    let err = parse_reference_line_from(dated, ReferenceInstrument::Gsm19).expect_err("date");
    assert_eq!(err.to_string(), "a GSM-19 does not send a date");
    assert!(parse_reference_line_from(dated, ReferenceInstrument::Gsm90).is_ok());
    // Both send a time of day with a quality figure.
    for instrument in [ReferenceInstrument::Gsm90, ReferenceInstrument::Gsm19] {
        assert!(parse_reference_line_from("120000.0 47513.27 99", instrument).is_ok());
    }
}

#[test]
fn a_line_just_before_midnight_received_just_after_belongs_to_the_previous_day() {
    let line = parse_reference_line("235959.9 47513.27 99").expect("valid");
    let received = utc(2027, 1, 1, 0, 0, 0, 300);
    assert_eq!(
        line.time.resolve(received),
        utc(2026, 12, 31, 23, 59, 59, 900)
    );
}

#[test]
fn a_line_just_after_midnight_received_just_before_belongs_to_the_next_day() {
    let time = time_of_day(0, 0, 0, 100);
    let received = utc(2028, 2, 28, 23, 59, 59, 900);
    assert_eq!(
        resolve_time_of_day(time, received),
        utc(2028, 2, 29, 0, 0, 0, 100)
    );
}

#[test]
fn an_ordinary_time_of_day_stays_on_the_receiving_day() {
    let time = time_of_day(12, 0, 0, 0);
    let received = utc(2026, 6, 15, 12, 0, 1, 200);
    assert_eq!(
        resolve_time_of_day(time, received),
        utc(2026, 6, 15, 12, 0, 0, 0)
    );
    // Twelve hours either way: the earlier day.
    let received = utc(2026, 6, 15, 12, 0, 0, 0);
    assert_eq!(
        resolve_time_of_day(time_of_day(0, 0, 0, 0), received),
        utc(2026, 6, 15, 0, 0, 0, 0)
    );
    let received = utc(2026, 6, 15, 11, 0, 0, 0);
    assert_eq!(
        resolve_time_of_day(time_of_day(23, 0, 0, 0), received),
        utc(2026, 6, 14, 23, 0, 0, 0)
    );
}

#[test]
fn display_writes_the_instrument_layouts() {
    let dated = ReferenceLine {
        time: ReferenceTime::Utc(utc(2026, 5, 21, 14, 30, 15, 0)),
        f_nt: 47_513.27,
        quality: Some(9),
        gradient: None,
    };
    assert_eq!(dated.to_string(), "05-21-2026 143015  47513.27 09");
    let v7 = ReferenceLine {
        time: ReferenceTime::TimeOfDay(time_of_day(14, 30, 15, 0)),
        ..dated
    };
    assert_eq!(v7.to_string(), "143015.0 47513.27 09");
    let gsm19 = ReferenceLine {
        quality: None,
        gradient: Some(-0.5),
        time: ReferenceTime::TimeOfDay(time_of_day(0, 0, 1, 250)),
        ..dated
    };
    assert_eq!(gsm19.to_string(), "000001.25 47513.27 -0.50");
}

/// F at the instruments' 0.01 nT resolution within the plausible range.
fn field() -> impl Strategy<Value = f64> {
    (1_500_000i64..=12_000_000).prop_map(|hundredths| hundredths as f64 / 100.0)
}

/// Times of day at up to millisecond resolution.
fn any_time_of_day() -> impl Strategy<Value = NaiveTime> {
    (0u32..24, 0u32..60, 0u32..60, 0u32..1000).prop_map(|(h, m, s, ms)| time_of_day(h, m, s, ms))
}

proptest! {
    #[test]
    fn dated_lines_round_trip(
        days in 0i64..(9999 - 1000) * 365,
        time in any_time_of_day(),
        f_nt in field(),
        quality in proptest::option::of(0u16..100),
    ) {
        let date = NaiveDate::from_ymd_opt(1000, 1, 1).expect("date")
            + chrono::TimeDelta::days(days);
        let line = ReferenceLine {
            time: ReferenceTime::Utc(date.and_time(time).and_utc()),
            f_nt,
            quality,
            gradient: None,
        };
        prop_assert_eq!(parse_reference_line(&line.to_string()), Ok(line));
    }

    #[test]
    fn time_of_day_lines_round_trip(
        time in any_time_of_day(),
        f_nt in field(),
        extra in prop_oneof![
            Just((None, None)),
            (0u16..100).prop_map(|q| (Some(q), None)),
            (-100_000i64..100_000).prop_map(|g| (None, Some(g as f64 / 100.0))),
        ],
    ) {
        let (quality, gradient) = extra;
        let line = ReferenceLine {
            time: ReferenceTime::TimeOfDay(time),
            f_nt,
            quality,
            gradient,
        };
        let text = line.to_string();
        prop_assert_eq!(parse_reference_line(&text), Ok(line), "{}", text);
        // The instrument the line's shape suggests accepts it.
        prop_assert!(parse_reference_line_from(&text, line.likely_instrument()).is_ok());
    }

    #[test]
    fn a_resolved_time_of_day_is_within_twelve_hours_of_reception(
        time in any_time_of_day(),
        received_s in 0i64..4_000_000_000,
    ) {
        let received = DateTime::from_timestamp(received_s, 0).expect("time");
        let resolved = resolve_time_of_day(time, received);
        prop_assert_eq!(resolved.time(), time);
        prop_assert!((resolved - received).abs() <= chrono::TimeDelta::hours(12));
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,40}") {
        let _ = parse_reference_line(&text);
    }
}
