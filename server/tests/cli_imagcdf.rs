//! Black-box tests of `taratura convert --to imagcdf`: the real binary on a LemiBin day made
//! with the encoder; the ImagCDF file read back by our reader, by cdflib and by MagPy, every
//! value equal to the IAGA-2002 conversion of the same recording, every time stamp its time.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;
use taratura_shared::cdf::{AttrValue, CdfFile, Values};
use taratura_shared::iaga::parse_iaga;
use taratura_shared::protocol::{
    AcquisitionMode, ChecksumAlgorithm, DataFrame, GpsStatus, InstrumentTime, LemiBinHeader,
    LemiBinRecord, PcTime,
};
use taratura_tests::python::{magpy_and_cdflib, run_json};

fn taratura(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The frame of `second` s after 01:00:00: a 0.5 nT/min ramp and a 2 nT wave of 10 min on X,
/// the sensor warming 0.01 °C a minute.
fn frame(second: u32) -> DataFrame {
    let mut readings_ut = [[0f32; 3]; 10];
    for (i, reading) in readings_ut.iter_mut().enumerate() {
        let t = f64::from(second) - 0.3 + i as f64 * 0.1;
        let x = -23.4 + (0.5 * t / 60.0 + 2.0 * (std::f64::consts::TAU * t / 600.0).sin()) / 1000.0;
        *reading = [x as f32, 0.25, -1.5];
    }
    let (minute, sec) = (second / 60, second % 60);
    DataFrame {
        station: 22,
        time_mark: InstrumentTime::new(
            26,
            12,
            11,
            1 + (minute / 60) as u8,
            (minute % 60) as u8,
            sec as u8,
        )
        .expect("a valid time"),
        temp_sensor_raw: 2150 + (second / 60) as i16,
        temp_electronics_raw: 2875,
        dac_codes: [-21_000, 150, 20_500],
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

/// 30 minutes from 01:00:00 with 01:10:00–01:10:29 lost.
fn recording(dir: &Path) -> PathBuf {
    let mut bytes = LemiBinHeader::new("LEMI025_22_0003")
        .expect("valid id")
        .encode()
        .into_bytes();
    let received = chrono::DateTime::parse_from_rfc3339("2026-12-11T01:00:00.5Z")
        .expect("valid")
        .to_utc();
    for second in (0..1800).filter(|s| !(600..630).contains(s)) {
        let record = LemiBinRecord {
            frame: frame(second),
            pc_time: PcTime::from_utc(&received).expect("in range"),
        };
        bytes.extend_from_slice(&record.encode());
    }
    let path = dir.join("LEMI025_22_0003_2026-12-11.bin");
    std::fs::write(&path, bytes).expect("write the recording");
    path
}

fn run(args: &[&str]) {
    let output = taratura(args);
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

const SITE: [&str; 10] = [
    "--station",
    "AQU",
    "--station-name",
    "L'Aquila",
    "--source",
    "INGV",
    "--latitude",
    "42.383",
    "--longitude",
    "13.317",
];

/// `taratura convert INPUT --to TO --cadence CADENCE` at the test site, `--out OUT`.
fn convert(input: &Path, to: &str, cadence: &str, out: &Path) {
    let mut args = vec![
        "convert",
        input.to_str().expect("UTF-8"),
        "--to",
        to,
        "--cadence",
        cadence,
    ];
    args.extend(SITE);
    args.extend(["--out", out.to_str().expect("UTF-8")]);
    run(&args);
}

fn round_hundredths(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn doubles(file: &CdfFile, name: &str) -> Vec<f64> {
    match &file.variable(name).expect(name).values {
        Values::Double(v) => v.clone(),
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn a_day_as_imagcdf_has_the_standard_name_and_the_iaga_values() {
    let dir = tempfile::tempdir().expect("temp dir");
    let input = recording(dir.path());
    for (cadence, name, records) in [
        ("1s", "aqu_20261211_pt1s_1.cdf", 86_400),
        ("1min", "aqu_20261211_pt1m_1.cdf", 1440),
    ] {
        let out = dir.path().join(cadence);
        std::fs::create_dir_all(&out).expect("mkdir");
        let iaga_path = out.join("day.txt");
        convert(&input, "iaga2002", cadence, &iaga_path);
        let iaga = parse_iaga(&std::fs::read(&iaga_path).expect("read")).expect("IAGA-2002");
        // Into a directory: the standard's name.
        convert(&input, "imagcdf", cadence, &out);
        let cdf_path = out.join(name);
        assert!(cdf_path.is_file(), "{name} in {}", out.display());
        let file = CdfFile::parse(&std::fs::read(&cdf_path).expect("read")).expect("our reader");
        assert_eq!(
            file.global("IagaCode"),
            Some(&[AttrValue::Text("AQU".into())][..])
        );
        assert_eq!(
            file.global("SensorID"),
            Some(&[AttrValue::Text("LEMI025_22_0003".into())][..])
        );
        let x = doubles(&file, "GeomagneticFieldX");
        assert_eq!(x.len(), records);
        assert_eq!(iaga.records.len(), records);
        let mut present = 0;
        for (k, record) in iaga.records.iter().enumerate() {
            match record.values[0].value() {
                Some(v) => {
                    present += 1;
                    assert_eq!(round_hundredths(x[k]), v, "{cadence} record {k}");
                }
                None => assert_eq!(x[k], 99_999.0, "{cadence} record {k}"),
            }
        }
        assert!(present > 25 && present < records, "{present}");
    }
}

const READ_BOTH: &str = r#"
import json, sys, math
import cdflib
from magpy.stream import read

def plain(v):
    if hasattr(v, 'tolist'):
        v = v.tolist()
    if isinstance(v, float) and math.isnan(v):
        return None
    if isinstance(v, list):
        return [plain(x) for x in v]
    return v

path = sys.argv[1]
c = cdflib.CDF(path)
info = c.cdf_info()
out = {"globals": {k: plain(v) for k, v in c.globalattsget().items()},
       "zvariables": list(info.zVariables),
       # cdf_info() leaves LeapSecondUpdate unset in cdflib 1.3.3; the GDR's field is here.
       "leap_second_update": c._leap_second_updated}
times = c.varget("DataTimes")
out["times"] = [str(t) for t in cdflib.cdfepoch.encode_tt2000(times)]
out["publication"] = str(cdflib.cdfepoch.encode_tt2000(c.globalattsget()["PublicationDate"][0]))
out["variables"] = {}
for name in ["GeomagneticFieldX", "GeomagneticFieldY", "GeomagneticFieldZ", "Temperature1", "Temperature2"]:
    out["variables"][name] = {"attributes": {k: plain(v) for k, v in c.varattsget(name).items()},
                              "values": plain(c.varget(name))}
st = read(path)
out["magpy"] = {
    "records": len(st),
    "station": st.header.get("StationIAGAcode"),
    "level": st.header.get("DataPublicationLevel"),
    "format": st.header.get("DataFormat"),
    "times": [t.isoformat() for t in st._get_column("time")],
    "x": plain(st._get_column("x")),
    "t1": plain(st._get_column("t1")),
    "t2": plain(st._get_column("t2")),
}
print(json.dumps(out))
"#;

#[test]
fn cdflib_and_magpy_read_the_day_as_converted() {
    let Some(python) = magpy_and_cdflib() else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let input = recording(dir.path());
    for (cadence, records) in [("1s", 86_400usize), ("1min", 1440)] {
        let out = dir.path().join(cadence);
        std::fs::create_dir_all(&out).expect("mkdir");
        let iaga_path = out.join("day.txt");
        let cdf_path = out.join("day.cdf");
        convert(&input, "iaga2002", cadence, &iaga_path);
        convert(&input, "imagcdf", cadence, &cdf_path);
        let iaga = parse_iaga(&std::fs::read(&iaga_path).expect("read")).expect("IAGA-2002");
        let ours = CdfFile::parse(&std::fs::read(&cdf_path).expect("read")).expect("our reader");
        let read = run_json(&python, READ_BOTH, &[&cdf_path]);

        let globals = &read["globals"];
        for (name, value) in [
            ("FormatDescription", "INTERMAGNET CDF Format"),
            ("FormatVersion", "1.3"),
            ("Title", "Geomagnetic time series data"),
            ("IagaCode", "AQU"),
            ("ElementsRecorded", "XYZ"),
            ("PublicationLevel", "1"),
            ("ObservatoryName", "L'Aquila"),
            ("Institution", "INGV"),
            ("VectorSensOrient", "XYZ"),
            ("StandardLevel", "None"),
            ("Source", "institute"),
        ] {
            assert_eq!(globals[name], Value::from(vec![value]), "{name}: {globals}");
        }
        assert_eq!(
            globals["Latitude"],
            serde_json::json!([42.383]),
            "{globals}"
        );
        assert_eq!(
            globals["Longitude"],
            serde_json::json!([13.317]),
            "{globals}"
        );
        assert_eq!(
            globals["Elevation"],
            serde_json::json!([99999.0]),
            "{globals}"
        );
        assert_eq!(read["leap_second_update"], 20170101);
        let publication = read["publication"].as_str().expect("a date");
        assert!(publication.starts_with("20"), "{publication}");
        let now = chrono::Utc::now();
        let published =
            chrono::NaiveDateTime::parse_from_str(&publication[..19], "%Y-%m-%dT%H:%M:%S")
                .expect("a time")
                .and_utc();
        assert!(
            (now - published).num_seconds().abs() < 600,
            "{publication} vs {now}"
        );
        assert_eq!(
            read["zvariables"],
            serde_json::json!([
                "DataTimes",
                "GeomagneticFieldX",
                "GeomagneticFieldY",
                "GeomagneticFieldZ",
                "Temperature1",
                "Temperature2"
            ])
        );

        // cdflib: the TT2000 stamps are the records' times, the values ours and the IAGA's.
        let times = read["times"].as_array().expect("times");
        assert_eq!(times.len(), records);
        for (k, record) in iaga.records.iter().enumerate() {
            let expected = format!("{}.000000000", record.time.format("%Y-%m-%dT%H:%M:%S"));
            assert_eq!(times[k], Value::from(expected), "{cadence} time {k}");
        }
        let variables = &read["variables"];
        for (axis, name) in [
            "GeomagneticFieldX",
            "GeomagneticFieldY",
            "GeomagneticFieldZ",
        ]
        .iter()
        .enumerate()
        {
            let attributes = &variables[name]["attributes"];
            assert_eq!(
                attributes["FIELDNAM"],
                Value::from(format!("Geomagnetic Field Element {}", &name[16..]))
            );
            assert_eq!(attributes["UNITS"], "nT");
            assert_eq!(attributes["FILLVAL"], 99999.0);
            assert_eq!(attributes["VALIDMIN"], -88880.0);
            assert_eq!(attributes["VALIDMAX"], 88880.0);
            assert_eq!(attributes["DEPEND_0"], "DataTimes");
            assert_eq!(attributes["DISPLAY_TYPE"], "time_series");
            assert_eq!(attributes["LABLAXIS"], Value::from(&name[16..]));
            let theirs = variables[name]["values"].as_array().expect("values");
            let mine = doubles(&ours, name);
            assert_eq!(theirs.len(), records);
            for (k, record) in iaga.records.iter().enumerate() {
                let value = theirs[k].as_f64().expect("a number");
                assert_eq!(value, mine[k], "{name} {k}: cdflib and ours");
                match record.values[axis].value() {
                    Some(v) => assert_eq!(round_hundredths(value), v, "{name} {k}"),
                    None => assert_eq!(value, 99_999.0, "{name} {k}"),
                }
            }
        }
        for (name, label) in [
            ("Temperature1", "Temperature 1"),
            ("Temperature2", "Temperature 2"),
        ] {
            let attributes = &variables[name]["attributes"];
            assert_eq!(attributes["UNITS"], "Celsius");
            assert_eq!(attributes["LABLAXIS"], label);
            assert_eq!(attributes["DEPEND_0"], "DataTimes");
            assert_eq!(attributes["FILLVAL"], 99999.0);
        }
        let t1 = variables["Temperature1"]["values"]
            .as_array()
            .expect("values");
        let t2 = variables["Temperature2"]["values"]
            .as_array()
            .expect("values");
        // 02:00 at 1 s, minute 90 at 1 min: within the recording, the sensor at 21.5 °C plus
        // 0.01 °C a minute, the electronics at 28.75 °C.
        let (k, minutes) = if cadence == "1s" {
            (3600 + 900, 15.0)
        } else {
            (60 + 15, 15.0)
        };
        let expected_t1 = 21.5 + minutes * 0.01;
        assert!(
            (t1[k].as_f64().expect("T1") - expected_t1).abs() < 0.006,
            "{}",
            t1[k]
        );
        assert!(
            (t2[k].as_f64().expect("T2") - 28.75).abs() < 1e-9,
            "{}",
            t2[k]
        );
        assert_eq!(t1[0], 99999.0, "no temperature before the recording");

        // MagPy: the same records, times and values, the fill values as NaN.
        let magpy = &read["magpy"];
        assert_eq!(magpy["records"], records, "{}", magpy["format"]);
        assert_eq!(magpy["station"], "AQU");
        assert_eq!(magpy["level"], "1");
        assert!(
            magpy["format"]
                .as_str()
                .is_some_and(|f| f.starts_with("INTERMAGNET CDF Format")),
            "{}",
            magpy["format"]
        );
        let mx = magpy["x"].as_array().expect("x");
        let mt = magpy["times"].as_array().expect("times");
        let mt1 = magpy["t1"].as_array().expect("t1");
        for (k, record) in iaga.records.iter().enumerate() {
            assert_eq!(
                mt[k],
                Value::from(record.time.format("%Y-%m-%dT%H:%M:%S").to_string()),
                "MagPy time {k}"
            );
            match record.values[0].value() {
                Some(v) => assert_eq!(
                    round_hundredths(mx[k].as_f64().expect("x")),
                    v,
                    "MagPy x {k}"
                ),
                None => assert!(mx[k].is_null(), "MagPy x {k}: {}", mx[k]),
            }
            match t1[k].as_f64() {
                Some(v) if v != 99_999.0 => assert_eq!(mt1[k].as_f64(), Some(v), "MagPy t1 {k}"),
                _ => assert!(mt1[k].is_null(), "MagPy t1 {k}: {}", mt1[k]),
            }
        }
    }
}

#[test]
fn imagcdf_errors_are_one_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let input = recording(dir.path());
    let path = input.to_str().expect("UTF-8");
    let output = taratura(&["convert", path, "--to", "imagcdf"]);
    assert_eq!(output.status.code(), Some(2), "the cadence is required");
    assert!(String::from_utf8_lossy(&output.stderr).contains("--cadence"));
    let output = taratura(&[
        "convert",
        path,
        "--to",
        "imagcdf",
        "--cadence",
        "1s",
        "--station",
        "aq",
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("station code \"aq\" must be three upper-case letters or digits"),
        "{stderr}"
    );
    // To stdout: the bytes of the file.
    let output = taratura(&["convert", path, "--to", "imagcdf", "--cadence", "1min"]);
    assert!(output.status.success());
    assert_eq!(&output.stdout[..4], &[0xCD, 0xF3, 0x00, 0x01]);
    CdfFile::parse(&output.stdout).expect("a CDF file");
}
