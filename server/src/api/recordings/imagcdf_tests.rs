//! `GET /api/recordings/{name}/imagcdf`: a recorded day as ImagCDF, the same values as the
//! IAGA-2002 endpoint, named by the standard, with this server's observatory.

use std::sync::Arc;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use taratura_shared::api::Observatory;
use taratura_shared::cdf::{AttrValue, CdfFile, Values};
use taratura_shared::iaga::parse_iaga;
use taratura_shared::protocol::{
    AcquisitionMode, ChecksumAlgorithm, DataFrame, GpsStatus, InstrumentTime, LemiBinHeader,
    LemiBinRecord, PcTime,
};
use tower::ServiceExt;

use crate::api::test_support::login;
use crate::{AppState, app};

const NAME: &str = "LEMI025_22_0003_2026-12-11.bin";

fn frame(second: u32) -> DataFrame {
    let mut readings_ut = [[0f32; 3]; 10];
    for (i, reading) in readings_ut.iter_mut().enumerate() {
        let t = f64::from(second) + i as f64 * 0.1;
        *reading = [(-23.4 + t * 1e-5) as f32, 0.25, -1.5];
    }
    DataFrame {
        station: 22,
        time_mark: InstrumentTime::new(26, 12, 11, 1, (second / 60) as u8, (second % 60) as u8)
            .expect("valid"),
        temp_sensor_raw: 2150,
        temp_electronics_raw: 2875,
        dac_codes: [0; 3],
        bias_raw: [-17_760, 124, 17_336],
        reserved: 0,
        readings_ut,
        mode: AcquisitionMode::Pc,
        free_flash_percent: 50,
        supply_raw: 118,
        gps: GpsStatus::Active,
        checksum: 0,
    }
    .with_checksum(ChecksumAlgorithm::Sum8)
}

async fn state(dir: &std::path::Path) -> Arc<AppState> {
    let mut bytes = LemiBinHeader::new("LEMI025_22_0003")
        .expect("id")
        .encode()
        .into_bytes();
    let received = chrono::DateTime::from_timestamp(1_796_950_800, 0).expect("valid");
    for second in 0..600 {
        let record = LemiBinRecord {
            frame: frame(second),
            pc_time: PcTime::from_utc(&received).expect("in range"),
        };
        bytes.extend_from_slice(&record.encode());
    }
    std::fs::write(dir.join(NAME), bytes).expect("write");
    let mut state = AppState::for_tests().await;
    Arc::get_mut(&mut state)
        .expect("not shared yet")
        .recordings_dir = Some(dir.to_path_buf());
    state
        .storage
        .create_user(
            "anna",
            taratura_shared::api::Role::Observer,
            "anna-password",
        )
        .await
        .expect("user");
    state
}

async fn get(
    state: &Arc<AppState>,
    cookie: &str,
    path: &str,
) -> (StatusCode, header::HeaderMap, Vec<u8>) {
    let request = Request::get(path)
        .header(header::COOKIE, cookie)
        .body(Body::empty())
        .expect("request");
    let response = app(state.clone()).oneshot(request).await.expect("response");
    let status = response.status();
    let headers = response.headers().clone();
    let body = response
        .into_body()
        .collect()
        .await
        .expect("body")
        .to_bytes();
    (status, headers, body.to_vec())
}

#[tokio::test]
async fn a_recorded_day_as_imagcdf_holds_the_iaga2002_values() {
    let dir = tempfile::tempdir().expect("temp dir");
    let state = state(dir.path()).await;
    let cookie = login(&state, "anna", "anna-password").await;
    let (status, headers, body) = get(
        &state,
        &cookie,
        &format!("/api/recordings/{NAME}/imagcdf?cadence=1min"),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{}", String::from_utf8_lossy(&body));
    assert_eq!(headers[header::CONTENT_TYPE], "application/x-cdf");
    assert_eq!(
        headers[header::CONTENT_DISPOSITION],
        "attachment; filename=\"lem_20261211_pt1m_1.cdf\""
    );
    let cdf = CdfFile::parse(&body).expect("a CDF file");
    let (status, _, text) = get(
        &state,
        &cookie,
        &format!("/api/recordings/{NAME}/iaga2002?cadence=1min"),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    let iaga = parse_iaga(&text).expect("IAGA-2002");
    let Values::Double(x) = &cdf.variable("GeomagneticFieldX").expect("X").values else {
        panic!("doubles")
    };
    assert_eq!(x.len(), 1440);
    let mut present = 0;
    for (k, record) in iaga.records.iter().enumerate() {
        match record.values[0].value() {
            Some(v) => {
                present += 1;
                assert_eq!((x[k] * 100.0).round() / 100.0, v, "minute {k}");
            }
            None => assert_eq!(x[k], 99_999.0, "minute {k}"),
        }
    }
    assert_eq!(present, 9, "01:01 … 01:09");
    assert_eq!(
        cdf.global("SensorID"),
        Some(&[AttrValue::Text("LEMI025_22_0003".into())][..])
    );

    // With an observatory: its code, name and place, unless `station` names another.
    state.history.set_observatory(Observatory {
        code: "LAQ".into(),
        name: "L'Aquila".into(),
        latitude: Some(42.383),
        longitude: Some(13.317),
        elevation_m: Some(682.0),
    });
    let (_, headers, body) = get(
        &state,
        &cookie,
        &format!("/api/recordings/{NAME}/imagcdf?cadence=1s"),
    )
    .await;
    assert_eq!(
        headers[header::CONTENT_DISPOSITION],
        "attachment; filename=\"laq_20261211_pt1s_1.cdf\""
    );
    let cdf = CdfFile::parse(&body).expect("a CDF file");
    assert_eq!(
        cdf.global("ObservatoryName"),
        Some(&[AttrValue::Text("L'Aquila".into())][..])
    );
    assert_eq!(
        cdf.global("Elevation"),
        Some(&[AttrValue::Double(682.0)][..])
    );
    let (_, headers, _) = get(
        &state,
        &cookie,
        &format!("/api/recordings/{NAME}/imagcdf?cadence=1s&station=AQU"),
    )
    .await;
    assert_eq!(
        headers[header::CONTENT_DISPOSITION],
        "attachment; filename=\"aqu_20261211_pt1s_1.cdf\""
    );
}

#[tokio::test]
async fn what_cannot_be_served_is_named() {
    let dir = tempfile::tempdir().expect("temp dir");
    let state = state(dir.path()).await;
    let cookie = login(&state, "anna", "anna-password").await;
    let (status, _, body) = get(
        &state,
        &cookie,
        &format!("/api/recordings/{NAME}/imagcdf?cadence=5s"),
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(
        String::from_utf8_lossy(&body).contains("cadence \\\"5s\\\": give 1s or 1min"),
        "{}",
        String::from_utf8_lossy(&body)
    );
    let (status, _, _) = get(
        &state,
        &cookie,
        "/api/recordings/other_2026-12-11.bin/imagcdf?cadence=1s",
    )
    .await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    let (status, _, body) = get(
        &state,
        &cookie,
        &format!("/api/recordings/{NAME}/imagcdf?cadence=1s&station=aq"),
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(
        String::from_utf8_lossy(&body).contains("must be three upper-case letters"),
        "{}",
        String::from_utf8_lossy(&body)
    );
    let (status, _, _) = get(
        &state,
        "",
        &format!("/api/recordings/{NAME}/imagcdf?cadence=1s"),
    )
    .await;
    assert_eq!(status, StatusCode::UNAUTHORIZED);
}
