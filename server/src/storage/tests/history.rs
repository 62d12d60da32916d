//! The history records on every backend: observatories, instruments, coefficient sets.

use taratura_shared::api::{CoefficientSetKind, LEMI025, Observatory, RecordSource};
use taratura_shared::coefficients::Coefficients;

use super::{at, calibration};
use crate::storage::DATABASE_FILE;
use crate::storage::{
    InstrumentQuery, InstrumentSighting, NewCoefficientSet, SqliteStorage, Storage, StorageError,
};

on_every_backend!(
    the_own_observatory_is_one_and_kept,
    instruments_are_found_by_serial_station_and_observatory,
    coefficient_sets_keep_their_order_bits_and_ids,
    calibrations_are_found_by_serial_number,
);

fn observatory(code: &str, name: &str) -> Observatory {
    Observatory {
        code: code.into(),
        name: name.into(),
        latitude: Some(42.38),
        longitude: Some(13.32),
        elevation_m: Some(682.0),
    }
}

async fn the_own_observatory_is_one_and_kept(storage: &dyn Storage) {
    assert_eq!(storage.own_observatory().await.expect("read"), None);
    let laq = observatory("LAQ", "L'Aquila");
    storage.set_own_observatory(&laq).await.expect("set");
    assert_eq!(
        storage.own_observatory().await.expect("read"),
        Some(laq.clone())
    );
    // Another observatory known (an instrument came from there) does not move this server.
    storage
        .upsert_observatory(&observatory("DUR", "Duronia"))
        .await
        .expect("upsert");
    assert_eq!(storage.own_observatory().await.expect("read"), Some(laq));
    // The server moved to Lampedusa: the one and only own observatory.
    let lmp = observatory("LMP", "Lampedusa");
    storage.set_own_observatory(&lmp).await.expect("move");
    assert_eq!(storage.own_observatory().await.expect("read"), Some(lmp));
    let codes: Vec<String> = storage
        .list_observatories()
        .await
        .expect("list")
        .into_iter()
        .map(|o| o.code)
        .collect();
    assert_eq!(codes, ["DUR", "LAQ", "LMP"]);
    // A name corrected in place.
    storage
        .upsert_observatory(&observatory("DUR", "Duronia (IS)"))
        .await
        .expect("rename");
    let all = storage.list_observatories().await.expect("list");
    assert_eq!(all[0].name, "Duronia (IS)");
}

fn sighting(
    serial: u32,
    station: Option<u8>,
    observatory: Option<&str>,
    seconds: i64,
) -> InstrumentSighting {
    InstrumentSighting {
        model: LEMI025.into(),
        serial_number: serial,
        station,
        observatory: observatory.map(str::to_string),
        time: at(seconds),
    }
}

async fn instruments_are_found_by_serial_station_and_observatory(storage: &dyn Storage) {
    storage
        .instrument_seen(&sighting(3, Some(22), Some("LAQ"), 0))
        .await
        .expect("seen");
    storage
        .instrument_seen(&sighting(7, Some(9), Some("DUR"), 10))
        .await
        .expect("seen");
    // Seen again, at Lampedusa, station unknown this time: the station is kept.
    storage
        .instrument_seen(&sighting(3, None, Some("LMP"), 100))
        .await
        .expect("seen");
    let all = storage
        .find_instruments(&InstrumentQuery::default())
        .await
        .expect("find");
    assert_eq!(all.len(), 2);
    let three = &all[0];
    assert_eq!(
        (
            three.serial_number,
            three.station,
            three.observatory.as_deref()
        ),
        (3, Some(22), Some("LMP"))
    );
    assert_eq!((three.first_seen, three.last_seen), (at(0), at(100)));
    assert_eq!(three.source, RecordSource::Local);
    assert_eq!(three.model, LEMI025);
    let find = |query: InstrumentQuery| async move {
        storage
            .find_instruments(&query)
            .await
            .expect("find")
            .into_iter()
            .map(|i| i.serial_number)
            .collect::<Vec<_>>()
    };
    assert_eq!(
        find(InstrumentQuery {
            serial_number: Some(7),
            ..Default::default()
        })
        .await,
        [7]
    );
    assert_eq!(
        find(InstrumentQuery {
            station: Some(22),
            ..Default::default()
        })
        .await,
        [3]
    );
    assert_eq!(
        find(InstrumentQuery {
            observatory: Some("lmp".into()),
            ..Default::default()
        })
        .await,
        [3],
        "codes match without regard to case"
    );
    assert_eq!(
        find(InstrumentQuery {
            serial_number: Some(7),
            observatory: Some("LMP".into()),
            ..Default::default()
        })
        .await,
        Vec::<u32>::new()
    );
}

fn set(
    id: &str,
    serial: u32,
    seconds: i64,
    kind: CoefficientSetKind,
    k1x: f64,
) -> NewCoefficientSet {
    let mut coefficients = Coefficients::seed_example();
    coefficients.k1x = k1x;
    NewCoefficientSet {
        id: id.into(),
        model: LEMI025.into(),
        serial_number: serial,
        time: at(seconds),
        kind,
        observatory: Some("LAQ".into()),
        user: "anna".into(),
        session: (kind == CoefficientSetKind::Calibration).then_some(12),
        note: None,
        coefficients,
    }
}

async fn coefficient_sets_keep_their_order_bits_and_ids(storage: &dyn Storage) {
    // A float32 value with no short decimal form: it must come back bit for bit.
    let odd = f64::from(f32::from_bits(0x3F9E_0610));
    let sets = [
        set(
            "9a4b0d7e-0000-4000-8000-000000000001",
            3,
            0,
            CoefficientSetKind::Read,
            -1.0e-3,
        ),
        set(
            "9a4b0d7e-0000-4000-8000-000000000002",
            3,
            50,
            CoefficientSetKind::Calibration,
            odd,
        ),
        set(
            "9a4b0d7e-0000-4000-8000-000000000003",
            4,
            60,
            CoefficientSetKind::Import,
            2.0,
        ),
        set(
            "9a4b0d7e-0000-4000-8000-000000000004",
            3,
            70,
            CoefficientSetKind::Restore,
            -1.0e-3,
        ),
    ];
    for s in &sets {
        assert!(storage.save_coefficient_set(s).await.expect("save"));
    }
    // A retried push of the same set: stored once.
    assert!(!storage.save_coefficient_set(&sets[1]).await.expect("again"));
    let of_three = storage.coefficient_sets(LEMI025, 3).await.expect("list");
    let ids: Vec<&str> = of_three.iter().map(|s| s.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "9a4b0d7e-0000-4000-8000-000000000001",
            "9a4b0d7e-0000-4000-8000-000000000002",
            "9a4b0d7e-0000-4000-8000-000000000004"
        ]
    );
    let kinds: Vec<CoefficientSetKind> = of_three.iter().map(|s| s.kind).collect();
    assert_eq!(
        kinds,
        [
            CoefficientSetKind::Read,
            CoefficientSetKind::Calibration,
            CoefficientSetKind::Restore
        ]
    );
    assert_eq!(of_three[1].coefficients.k1x.to_bits(), odd.to_bits());
    assert_eq!(of_three[1].session, Some(12));
    assert_eq!(of_three[1].time, at(50));
    assert_eq!(of_three[1].observatory.as_deref(), Some("LAQ"));
    assert_eq!(of_three[1].user, "anna");
    assert_eq!(
        storage
            .coefficient_sets(LEMI025, 4)
            .await
            .expect("list")
            .len(),
        1
    );
    assert!(
        storage
            .coefficient_sets(LEMI025, 5)
            .await
            .expect("list")
            .is_empty()
    );

    let mut bad = set(
        "9a4b0d7e-0000-4000-8000-000000000005",
        3,
        80,
        CoefficientSetKind::Import,
        1.0,
    );
    bad.coefficients.k2y = f64::NAN;
    let err = storage
        .save_coefficient_set(&bad)
        .await
        .expect_err("NaN refused");
    assert!(matches!(err, StorageError::Coefficients(_)), "{err}");
    assert_eq!(
        storage
            .coefficient_sets(LEMI025, 3)
            .await
            .expect("list")
            .len(),
        3
    );
}

async fn calibrations_are_found_by_serial_number(storage: &dyn Storage) {
    let first = storage
        .create_calibration(&calibration(3, 0))
        .await
        .expect("create");
    let mut done = calibration(3, 0);
    done.status = taratura_shared::api::CalibrationStatus::Done;
    storage
        .update_calibration(first, &done)
        .await
        .expect("finish");
    let other = storage
        .create_calibration(&calibration(4, 10))
        .await
        .expect("create");
    let second = storage
        .create_calibration(&calibration(3, 20))
        .await
        .expect("create");
    let of_three: Vec<i64> = storage
        .calibrations_of(3)
        .await
        .expect("list")
        .into_iter()
        .map(|(id, _)| id)
        .collect();
    assert_eq!(of_three, [first, second]);
    let of_four = storage.calibrations_of(4).await.expect("list");
    assert_eq!(of_four.len(), 1);
    assert_eq!(of_four[0].0, other);
    assert_eq!(of_four[0].1.observatory.as_deref(), Some("LAQ"));
}
