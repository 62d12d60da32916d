use std::time::Duration;

use taratura_shared::Axis;

use super::*;
use crate::simulator::clock::{self, VirtualClock};

fn start() -> DateTime<Utc> {
    DateTime::from_timestamp(1_767_268_800, 0).expect("valid time")
}

fn simulation(truth: Truth) -> SimShared {
    SimShared::new(truth, 3, VirtualClock::new(start(), 1.0)).expect("valid truth")
}

/// A world an operator and a calibration have changed from the truth's initial state.
fn changed_world() -> SimShared {
    let shared = simulation(Truth::default());
    {
        let mut state = shared.lock();
        let t = shared.clock().now_s();
        state.model.set_dac(Axis::Z, 1234, t);
        let mut block = state.model.stored().to_protocol_block();
        block[11] *= 1.01; // K1z
        state.model.set_stored(block);
        state.model.rotate_deg(Axis::X, 33.0);
        state.model.tilt_arcmin(Axis::Y, 2.5);
        state.firmware.resume(false, AcquisitionMode::Pc, -3600);
    }
    shared
}

fn capture(shared: &SimShared, simulation_s: f64) -> SavedWorld {
    SavedWorld::capture(
        &shared.lock(),
        truth_fingerprint(shared.truth()),
        simulation_s,
    )
}

#[test]
fn a_saved_world_comes_back_exactly() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("simulator").join("state.json");
    let before = changed_world();
    let saved = capture(&before, 1_767_270_000.5);
    write_atomically(&path, &saved).expect("written");
    assert!(
        !sibling(&path, "tmp").exists(),
        "the temporary file was renamed"
    );

    let world = load(&path, &Truth::default())
        .into_resumed()
        .expect("resumed");
    assert_eq!(world.simulation_time, utc_of(1_767_270_000.5));
    let after = simulation(Truth::default());
    world.apply(&mut after.lock());
    // Bit for bit: coefficients, DAC steps still settling, the rotation matrix.
    assert_eq!(capture(&after, 1_767_270_000.5), saved);
    let state = after.lock();
    assert_eq!(state.model.dac_codes()[2], 1234);
    assert_eq!(state.model.orientation().preset(), None);
    assert!(!state.firmware.is_recording());
    assert_eq!(state.firmware.mode(), AcquisitionMode::Pc);
    assert_eq!(state.firmware.clock_offset_s(), -3600);
}

#[test]
fn the_file_names_its_parts() {
    let saved = capture(&changed_world(), 1_767_268_800.0);
    let text = serde_json::to_value(&saved).expect("JSON");
    assert_eq!(text["format"], 1);
    assert_eq!(text["simulation_time"], "2026-01-01T12:00:00Z");
    assert_eq!(text["instrument"]["recording"], false);
    assert_eq!(text["instrument"]["acquisition_mode"], 2);
    assert_eq!(text["instrument"]["dacs"][2]["code"], 1234);
    assert!(text["instrument"]["stored_coefficients"]["K1z"].is_number());
    assert_eq!(text["sensor"]["preset"], serde_json::Value::Null);
    assert_eq!(text["truth_sha256"].as_str().map(str::len), Some(64));
}

#[test]
fn the_clock_never_resumes_before_the_saved_time() {
    let shared = simulation(Truth::default());
    let later = start() + chrono::Duration::seconds(600);
    let world_at = |time: DateTime<Utc>| {
        capture(&shared, clock::unix_seconds(time))
            .check()
            .expect("valid")
    };
    // Ran ahead of the wall clock (a rate above 1): resumes where it was.
    assert_eq!(resume_time(Some(&world_at(later)), start()), later);
    // Saved long ago: real time went on.
    assert_eq!(resume_time(Some(&world_at(start())), later), later);
    assert_eq!(resume_time(None, start()), start());
}

#[test]
fn a_corrupt_file_is_set_aside_and_the_simulation_starts_fresh() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("state.json");
    let whole = serde_json::to_string(&capture(&changed_world(), 1.0)).expect("JSON");
    // Cut in the middle, as by a crash of a writer that did not write atomically.
    let truncated = &whole[..whole.len() / 2];
    std::fs::write(&path, truncated).expect("write");
    let Loaded::Corrupt(reason) = load(&path, &Truth::default()) else {
        panic!("a truncated file is corrupt");
    };
    assert!(
        reason.starts_with("not a saved simulator state: EOF"),
        "{reason}"
    );
    assert!(!path.exists());
    let kept = dir.path().join("state.json.corrupt");
    assert_eq!(std::fs::read_to_string(&kept).expect("kept"), truncated);
}

/// Damage done to a saved world.
type Spoil = fn(&mut SavedWorld);

#[test]
fn impossible_values_are_corrupt_too() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("state.json");
    let good = capture(&changed_world(), 1.0);
    let cases: [(Spoil, &str); 3] = [
        (
            |w| w.sensor.matrix[0][0] = 2.0,
            "sensor.matrix is not a rotation",
        ),
        (
            |w| w.instrument.acquisition_mode = 9,
            "instrument.acquisition_mode is 9",
        ),
        (
            |w| w.format = 2,
            "format is 2; this simulator reads format 1",
        ),
    ];
    for (spoil, expected) in cases {
        let mut world = good.clone();
        spoil(&mut world);
        write_atomically(&path, &world).expect("written");
        let Loaded::Corrupt(reason) = load(&path, &Truth::default()) else {
            panic!("{expected}: not corrupt");
        };
        assert!(reason.starts_with(expected), "{reason}");
    }
    // A DAC whose steps do not add up to its code.
    let mut text = serde_json::to_value(&good).expect("JSON");
    text["instrument"]["dacs"][2]["code"] = 5.into();
    std::fs::write(&path, text.to_string()).expect("write");
    assert_eq!(
        load(&path, &Truth::default()),
        Loaded::Corrupt("instrument.dacs[2]: its steps do not add up to its code".to_owned())
    );
}

#[test]
fn another_truth_or_no_file_starts_fresh() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("state.json");
    assert_eq!(load(&path, &Truth::default()), Loaded::Missing);
    write_atomically(&path, &capture(&changed_world(), 1.0)).expect("written");
    let mut other = Truth::default();
    other.site.f_nt += 1.0;
    assert_ne!(
        truth_fingerprint(&other),
        truth_fingerprint(&Truth::default())
    );
    assert_eq!(load(&path, &other), Loaded::OtherTruth);
    assert!(path.exists(), "not set aside: it is not corrupt");
}

fn read_world(path: &Path) -> Option<SavedWorld> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

#[tokio::test]
async fn saved_at_once_on_a_change_ahead_while_running_and_exactly_on_stop() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("state.json");
    let shared = Arc::new(simulation(Truth::default()));
    let cancel = CancellationToken::new();
    let task = tokio::spawn(keep_saved(shared.clone(), path.clone(), cancel.clone()));
    // Written as soon as it starts; the time a little ahead of the clock (2 s at rate 1).
    tokio::time::sleep(Duration::from_millis(50)).await;
    let first = read_world(&path).expect("saved at start");
    let ahead = clock::unix_seconds(first.simulation_time) - shared.clock().now_s();
    assert!((1.5..=2.0).contains(&ahead), "{ahead}");

    shared
        .lock()
        .model
        .set_dac(Axis::Y, -777, shared.clock().now_s());
    shared.mark_changed();
    // Well before the next periodic save.
    let deadline = tokio::time::Instant::now() + SAVE_PERIOD / 2;
    while read_world(&path).is_none_or(|w| w.instrument.dacs[1].code() != -777) {
        assert!(
            tokio::time::Instant::now() < deadline,
            "the DAC change was not saved at once"
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    }

    cancel.cancel();
    task.await.expect("stopped");
    let last = read_world(&path).expect("saved on stop");
    let behind = shared.clock().now_s() - clock::unix_seconds(last.simulation_time);
    assert!((0.0..0.5).contains(&behind), "{behind}");
}
