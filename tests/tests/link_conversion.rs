//! A day the server recorded from the simulator, with a hole in it (the instrument fell
//! silent), converted by `taratura convert` to 1-second and 1-minute IAGA-2002: as many values
//! as recorded seconds, the hole marked 99999 and never filled across, minutes only where
//! their filter window holds 90 % of its weight; and MagPy reads both files alike.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Duration;

use chrono::{DateTime, TimeDelta, Utc};
use serde_json::{Value, json};
use taratura_shared::iaga::{IagaFile, parse_iaga};
use taratura_shared::protocol::LemiBinReader;
use taratura_tests::magpy::{magpy_python, magpy_summaries};
use taratura_tests::server::{TaraturaServer, taratura_bin};

const WAIT: Duration = Duration::from_secs(60);

fn convert(input: &Path, cadence: &str, out: &Path) -> IagaFile {
    let output = std::process::Command::new(taratura_bin())
        .arg("convert")
        .arg(input)
        .args([
            "--to",
            "iaga2002",
            "--cadence",
            cadence,
            "--station",
            "LAQ",
            "--out",
        ])
        .arg(out)
        .output()
        .expect("taratura convert runs");
    assert!(
        output.status.success(),
        "convert {cadence}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    parse_iaga(&std::fs::read(out).expect("written")).expect("IAGA-2002")
}

fn value_at(file: &IagaFile, time: DateTime<Utc>) -> Option<Option<f64>> {
    let naive = time.naive_utc();
    file.records
        .binary_search_by(|r| r.time.cmp(&naive))
        .ok()
        .map(|i| file.records[i].values[0].value())
}

#[tokio::test]
async fn a_recorded_day_with_a_hole_converts_to_seconds_and_minutes() {
    let mut server = TaraturaServer::simulated(60.0, &["--sensor-id", "LEMI025_22_0003"]).await;
    let admin = server.admin().await;
    let frames =
        |at_least: u64| move |s: &Value| s["counters"]["frames"].as_u64().unwrap_or(0) >= at_least;
    admin
        .wait_status(WAIT, "5 minutes recorded", frames(300))
        .await;
    // Two seconds of silence at 60×: about two simulated minutes without a frame.
    let (code, state) = admin
        .post(
            "/api/simulator/fault",
            json!({"kind": "silent", "seconds": 2.0}),
        )
        .await;
    assert_eq!(code, 200, "{state}");
    let before = admin.status().await["counters"]["frames"]
        .as_u64()
        .unwrap_or(0);
    admin
        .wait_status(WAIT, "6 more minutes recorded", frames(before + 360))
        .await;
    assert!(server.terminate().await.success());

    let dir = server.data_dir().join("recordings");
    let files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("recordings")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    // Started just before midnight UT, a recording spans two day files; take the longer.
    let input = files
        .iter()
        .max_by_key(|f| std::fs::metadata(f).map(|m| m.len()).unwrap_or(0))
        .expect("a recording")
        .clone();
    let bytes = std::fs::read(&input).expect("read");
    let marks: BTreeSet<DateTime<Utc>> = LemiBinReader::new(&bytes)
        .expect("LemiBin")
        .filter_map(|r| r.ok())
        .filter_map(|r| r.frame.time_mark.to_utc().ok())
        .collect();
    // Each frame holds the second after its mark (time shift 0 … 1 s): a recorded second is
    // covered by the frame of its mark. The hole: the longest run without frames.
    let (hole_start, hole_end) = marks
        .iter()
        .zip(marks.iter().skip(1))
        .max_by_key(|(a, b)| **b - **a)
        .map(|(a, b)| (*a, *b))
        .expect("frames");
    let hole = (hole_end - hole_start).num_seconds();
    assert!(hole >= 60, "a hole of {hole} s from the silence");

    let tmp = tempfile::tempdir().expect("temp dir");
    let second_path = tmp.path().join("laq_sec.sec");
    let minute_path = tmp.path().join("laq_min.min");
    let seconds = convert(&input, "1s", &second_path);
    let minutes = convert(&input, "1min", &minute_path);
    let days = seconds.records.len() / 86_400;
    assert!(days >= 1 && seconds.records.len() == days * 86_400);
    assert_eq!(minutes.records.len(), days * 1_440);

    // Seconds: every value lies within 3 s of a recorded frame (the 10 Hz filter reaches
    // ±1.6 s), and every second with frames for 3 s either side has its value.
    let present: Vec<DateTime<Utc>> = seconds
        .records
        .iter()
        .filter(|r| r.values[0].value().is_some())
        .map(|r| r.time.and_utc())
        .collect();
    let near = |t: DateTime<Utc>, reach: i64| {
        marks
            .range(t - TimeDelta::seconds(reach)..=t + TimeDelta::seconds(reach))
            .next()
            .is_some()
    };
    for &t in &present {
        assert!(near(t, 3), "a value at {t}, more than 3 s from any frame");
    }
    let inside: Vec<&DateTime<Utc>> = marks
        .iter()
        .filter(|&&m| (-3..=3).all(|d| marks.contains(&(m + TimeDelta::seconds(d)))))
        .collect();
    for &m in &inside {
        assert!(
            matches!(value_at(&seconds, *m), Some(Some(_))),
            "no value at {m}, recorded on both sides"
        );
    }
    let recorded = marks.len();
    assert!(
        present.len().abs_diff(recorded) <= 2 * 3 * 4,
        "{} values for {recorded} recorded seconds",
        present.len()
    );
    // The hole stays a hole, second by second and minute by minute.
    let mut t = hole_start + TimeDelta::seconds(4);
    while t < hole_end - TimeDelta::seconds(3) {
        assert_eq!(value_at(&seconds, t), Some(None), "{t} is in the hole");
        t += TimeDelta::seconds(1);
    }
    let minute_of = |t: DateTime<Utc>| t - TimeDelta::seconds(t.timestamp().rem_euclid(60));
    let mut m = minute_of(hole_start) + TimeDelta::minutes(1);
    let mut checked = 0;
    while m < hole_end {
        // A minute whose centre is 10 s or more inside the hole lacks more than 10 % of the
        // weight (σ 15.9 s): missing.
        if m - hole_start >= TimeDelta::seconds(10) && hole_end - m >= TimeDelta::seconds(10) {
            assert_eq!(
                value_at(&minutes, m),
                Some(None),
                "minute {m} is in the hole"
            );
            checked += 1;
        }
        m += TimeDelta::minutes(1);
    }
    assert!(checked >= 1, "the hole covers a minute");
    eprintln!(
        "{recorded} recorded seconds, {} values at 1 s, a hole of {hole} s, {checked} minutes \
         missing in it",
        present.len()
    );
    // And a minute whose whole window (±45 s) was recorded has its value.
    let full = marks
        .iter()
        .map(|&t| minute_of(t))
        .find(|&m| (-46..=46).all(|d| marks.contains(&(m + TimeDelta::seconds(d)))))
        .expect("a fully recorded minute");
    assert!(matches!(value_at(&minutes, full), Some(Some(_))), "{full}");

    // MagPy reads both files as we wrote them.
    let Some(python) = magpy_python() else { return };
    let read = magpy_summaries(&python, &[second_path, minute_path]);
    for (summary, ours) in [(&read[0], &seconds), (&read[1], &minutes)] {
        let values = ours
            .records
            .iter()
            .filter(|r| r.values[0].value().is_some())
            .count();
        assert_eq!(summary["records"], ours.records.len(), "{summary}");
        assert_eq!(summary["station"], "LAQ", "{summary}");
        assert_eq!(summary["present"], values, "{summary}");
    }
}
