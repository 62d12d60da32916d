//! The reference store: order, duplicates, retention, windows, live subscribers.

use chrono::{DateTime, TimeDelta, Utc};
use taratura_shared::api::{ReferenceReading, ReferenceSource};
use taratura_shared::math::MathError;

use super::ReferenceStore;

fn t(seconds: i64) -> DateTime<Utc> {
    DateTime::from_timestamp(1_790_000_000 + seconds, 0).expect("time")
}

fn reading(seconds: i64, f_nt: f64, source: ReferenceSource) -> ReferenceReading {
    ReferenceReading {
        time: t(seconds),
        f_nt,
        quality: None,
        source,
    }
}

fn gsm(seconds: i64, f_nt: f64) -> ReferenceReading {
    reading(seconds, f_nt, ReferenceSource::Gsm90)
}

fn times(readings: &[ReferenceReading]) -> Vec<i64> {
    readings
        .iter()
        .map(|r| r.time.timestamp() - 1_790_000_000)
        .collect()
}

#[test]
fn readings_are_kept_sorted_whatever_the_arrival_order() {
    let store = ReferenceStore::default();
    for s in [5, 1, 3, 9, 2] {
        assert_eq!(store.push(gsm(s, 47_000.0 + s as f64)), Ok(()));
    }
    assert_eq!(times(&store.recent(10)), [1, 2, 3, 5, 9]);
    assert_eq!(times(&store.recent(2)), [5, 9]);
    assert_eq!(store.recent(0), []);
    assert_eq!(store.len(), 5);
}

#[test]
fn same_time_and_source_replaces_other_sources_stay() {
    let store = ReferenceStore::default();
    store.push(gsm(10, 47_000.0)).expect("stored");
    store
        .push(reading(10, 47_001.0, ReferenceSource::Manual))
        .expect("stored");
    store.push(gsm(10, 47_002.0)).expect("stored");
    let stored = store.recent(10);
    assert_eq!(stored.len(), 2);
    let gsm_f: Vec<f64> = stored
        .iter()
        .filter(|r| r.source == ReferenceSource::Gsm90)
        .map(|r| r.f_nt)
        .collect();
    assert_eq!(gsm_f, [47_002.0]);
}

#[test]
fn uploading_the_same_batch_twice_does_not_double_it() {
    let store = ReferenceStore::default();
    store.push(gsm(30, 46_000.0)).expect("stored");
    let batch: Vec<_> = (0..60)
        .step_by(10)
        .map(|s| reading(s, 47_000.0 + s as f64, ReferenceSource::Iaga))
        .collect();
    assert_eq!(store.extend(batch.clone()), Ok(6));
    assert_eq!(store.extend(batch), Ok(6));
    let stored = store.recent(100);
    // Six IAGA readings and the GSM one at 30 s (another source at the same time stays).
    assert_eq!(times(&stored), [0, 10, 20, 30, 30, 40, 50]);
    assert_eq!(
        stored
            .iter()
            .filter(|r| r.source == ReferenceSource::Gsm90)
            .count(),
        1
    );
    // Within one batch the later duplicate wins.
    let dupes = vec![
        reading(70, 1.0, ReferenceSource::Iaga),
        reading(70, 2.0, ReferenceSource::Manual),
        reading(70, 3.0, ReferenceSource::Iaga),
    ];
    assert_eq!(store.extend(dupes), Ok(2));
    let at_70: Vec<(ReferenceSource, f64)> =
        store.recent(2).iter().map(|r| (r.source, r.f_nt)).collect();
    assert_eq!(
        at_70,
        [(ReferenceSource::Manual, 2.0), (ReferenceSource::Iaga, 3.0)]
    );
}

#[test]
fn old_readings_fall_out_of_the_retention() {
    let store = ReferenceStore::new(TimeDelta::seconds(100), 1000);
    store.push(gsm(0, 47_000.0)).expect("stored");
    store.push(gsm(100, 47_000.0)).expect("stored");
    assert_eq!(store.len(), 2, "exactly the retention is kept");
    store.push(gsm(101, 47_000.0)).expect("stored");
    assert_eq!(times(&store.recent(10)), [100, 101]);
    // Too old to keep: not stored, not broadcast.
    let mut live = store.subscribe();
    assert!(matches!(
        store.push(gsm(0, 47_000.0)),
        Err(super::ReadingRefused::TooOld { .. })
    ));
    assert!(live.try_recv().is_err());
    // A batch that reaches further back keeps only what is within the retention.
    let batch = (-50..=150).step_by(50).map(|s| gsm(s, 1.0));
    assert_eq!(store.extend(batch), Ok(3), "50, 100 and 150");
    assert_eq!(times(&store.recent(10)), [50, 100, 101, 150]);
}

#[test]
fn the_count_limit_drops_the_oldest() {
    let store = ReferenceStore::new(TimeDelta::days(1), 3);
    for s in 0..5 {
        store.push(gsm(s, 47_000.0)).expect("stored");
    }
    assert_eq!(times(&store.recent(10)), [2, 3, 4]);
    assert_eq!(store.extend((10..20).map(|s| gsm(s, 1.0))), Ok(3));
    assert_eq!(times(&store.recent(10)), [17, 18, 19]);
}

#[test]
fn window_statistics_of_f_in_the_interval() {
    let store = ReferenceStore::default();
    for (s, f) in [
        (0, 47_000.0),
        (60, 47_002.0),
        (120, 47_004.0),
        (180, 48_000.0),
    ] {
        store.push(gsm(s, f)).expect("stored");
    }
    let stats = store.window(t(0), t(120)).expect("three readings");
    assert_eq!(stats.count, 3);
    assert_eq!(stats.mean_nt, 47_002.0);
    assert_eq!(stats.std_dev_nt, Some(2.0));
    assert_eq!((stats.min_nt, stats.max_nt), (47_000.0, 47_004.0));
    assert_eq!((stats.first, stats.last), (t(0), t(120)));
    assert_eq!(store.window_mean(t(30), t(90)), Ok(47_002.0));
    assert_eq!(
        store.window(t(200), t(300)).expect_err("empty"),
        MathError::TooFewSamples {
            name: "reference F window",
            count: 0,
            in_interval: 0,
            settling: 0,
            required: 1
        }
    );
    assert_eq!(
        store.window(t(120), t(0)).expect_err("reversed"),
        MathError::ReversedInterval {
            start: t(120),
            end: t(0)
        }
    );
}

#[tokio::test]
async fn subscribers_receive_pushed_readings_not_uploaded_history() {
    let store = ReferenceStore::default();
    let mut live = store.subscribe();
    store
        .extend([reading(0, 47_000.0, ReferenceSource::Iaga)])
        .expect("stored");
    store.push(gsm(1, 47_001.0)).expect("stored");
    let received = live.recv().await.expect("one reading");
    assert_eq!(received, gsm(1, 47_001.0));
    assert!(live.try_recv().is_err());
}

#[test]
fn a_reading_dated_in_the_future_is_refused_and_wipes_nothing() {
    // The clock reads t(1000); a reading typed as 2062 instead of 2026 must not push the
    // real readings out of the retention.
    let store = ReferenceStore::default().with_clock(std::sync::Arc::new(|| t(1000)));
    for s in 0..10 {
        store.push(gsm(s, 47_000.0)).expect("stored");
    }
    let typo = gsm(36 * 365 * 86_400, 47_000.0);
    assert_eq!(
        store.push(typo.clone()),
        Err(super::ReadingRefused::InFuture {
            time: typo.time,
            now: t(1000)
        })
    );
    assert!(
        store
            .push(typo.clone())
            .expect_err("refused")
            .to_string()
            .contains("later than the clock")
    );
    // Up to two minutes ahead is a clock a little fast, not a wrong date.
    store
        .push(gsm(1000 + 120, 47_000.0))
        .expect("within the margin");
    // A batch reaching into the future is refused whole.
    let batch = vec![gsm(20, 1.0), gsm(21, 1.0), typo];
    assert!(matches!(
        store.extend(batch),
        Err(super::ReadingRefused::InFuture { .. })
    ));
    assert_eq!(store.len(), 11);
    assert_eq!(times(&store.recent(1)), [1120]);
}
