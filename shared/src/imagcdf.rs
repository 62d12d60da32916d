//! ImagCDF 1.3, INTERMAGNET's CDF format (the technical manual's "IMAGCDF INTERMAGNET Exchange
//! Format"), of filtered days: the global attributes the format defines, the variables
//! `GeomagneticFieldX`, `…Y`, `…Z` (the values of the IAGA-2002 conversion, as doubles) and
//! `Temperature1`, `Temperature2` (the sensor's and the electronics' temperatures, which the
//! 1-second standard requires, IMOS-42), all on one time variable `DataTimes` (TT2000, the
//! start of each sample period), missing values 99999.0, and the standard's file name.
//!
//! What the recording does not know is a documented placeholder (docs/formats.md): the
//! observatory's name is its code, an unknown latitude, longitude or elevation is 99999.0 (the
//! format's value for an unknown elevation), the institution is the `source` given. The data
//! are publication level 1 (as recorded, no baseline) and conform to no standard
//! (`StandardLevel` None): X, Y, Z are the sensor's axes, not geographic ones.

use chrono::{DateTime, Datelike, TimeDelta, Timelike, Utc};
use thiserror::Error;

use crate::cdf::tt2000::{LEAP_SECOND_LAST_UPDATED, Tt2000Error, tt2000_from_utc};
use crate::cdf::{AttrValue, CdfFile, CdfWriteError, Values, Variable};
use crate::convert::{Cadence, FilteredDay};

/// The value of a missing sample (and of an unknown coordinate).
pub const FILL_VALUE: f64 = 99_999.0;
/// The format version written.
pub const FORMAT_VERSION: &str = "1.3";
/// Publication level 1: the data as recorded at the observatory, no changes made.
pub const PUBLICATION_LEVEL: &str = "1";

/// Who measured where, and when the file is made.
#[derive(Debug, Clone, PartialEq)]
pub struct ImagCdfMetadata {
    /// The IAGA code (three upper-case letters or digits).
    pub iaga_code: String,
    pub observatory_name: String,
    pub institution: String,
    pub latitude: Option<f64>,
    pub longitude: Option<f64>,
    pub elevation_m: Option<f64>,
    /// When the file is made (the format's PublicationDate).
    pub publication_date: DateTime<Utc>,
    /// The instrument: the LemiBin sensor id, or `LEMI025_<station>`.
    pub sensor_id: String,
    /// Free-text lines on the conversion (the IAGA-2002 file's comments).
    pub comments: Vec<String>,
}

/// Why an ImagCDF file cannot be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImagCdfError {
    #[error("station code {0:?} must be three upper-case letters or digits (IAGA code)")]
    BadStationCode(String),
    #[error("a time stamp has no TT2000 value: {0}")]
    Time(#[from] Tt2000Error),
    #[error("writing the CDF file: {0}")]
    Cdf(#[from] CdfWriteError),
}

/// A made file: its standard name and its content.
#[derive(Debug, Clone, PartialEq)]
pub struct ImagCdf {
    pub file_name: String,
    pub file: CdfFile,
}

impl ImagCdf {
    pub fn to_bytes(&self) -> Result<Vec<u8>, ImagCdfError> {
        Ok(self.file.to_bytes()?)
    }
}

/// The cadence as an ISO 8601 duration, lower case, as in the file name.
fn duration(cadence: Cadence) -> &'static str {
    match cadence {
        Cadence::Second => "pt1s",
        Cadence::Minute => "pt1m",
    }
}

/// The file name of ImagCDF 1.3: `[iaga-code]_[date-time]_[cadence]_[publication-level].cdf`
/// in lower case; one UT day is `yyyymmdd`, more days are a "fragment" named by its full start
/// time `yyyymmdd_hhmmss`.
pub fn file_name(iaga_code: &str, day: &FilteredDay) -> String {
    let start = DateTime::<Utc>::UNIX_EPOCH + TimeDelta::milliseconds(day.start_ms);
    let date = if day.days() == 1 {
        format!("{:04}{:02}{:02}", start.year(), start.month(), start.day())
    } else {
        format!(
            "{:04}{:02}{:02}_{:02}{:02}{:02}",
            start.year(),
            start.month(),
            start.day(),
            start.hour(),
            start.minute(),
            start.second()
        )
    };
    format!(
        "{}_{date}_{}_{PUBLICATION_LEVEL}.cdf",
        iaga_code.to_ascii_lowercase(),
        duration(day.cadence)
    )
}

fn text(value: &str) -> AttrValue {
    AttrValue::Text(value.to_string())
}

/// A non-empty text: CDF text holds at least one byte.
fn or_placeholder(value: &str, placeholder: &str) -> AttrValue {
    if value.trim().is_empty() {
        text(placeholder)
    } else {
        text(value)
    }
}

fn data_variable(
    name: &str,
    values: &[Option<f64>],
    field_name: &str,
    units: &str,
    valid: (f64, f64),
    label: &str,
) -> Variable {
    Variable {
        name: name.to_string(),
        values: Values::Double(values.iter().map(|v| v.unwrap_or(FILL_VALUE)).collect()),
        attributes: vec![
            ("FIELDNAM".into(), text(field_name)),
            ("UNITS".into(), text(units)),
            ("FILLVAL".into(), AttrValue::Double(FILL_VALUE)),
            ("VALIDMIN".into(), AttrValue::Double(valid.0)),
            ("VALIDMAX".into(), AttrValue::Double(valid.1)),
            ("DEPEND_0".into(), text("DataTimes")),
            ("DISPLAY_TYPE".into(), text("time_series")),
            ("LABLAXIS".into(), text(label)),
        ],
    }
}

/// The ImagCDF file of filtered days.
pub fn imagcdf(day: &FilteredDay, meta: &ImagCdfMetadata) -> Result<ImagCdf, ImagCdfError> {
    let code = meta.iaga_code.as_str();
    let valid_code = code.len() == 3
        && code
            .bytes()
            .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit());
    if !valid_code {
        return Err(ImagCdfError::BadStationCode(code.to_string()));
    }
    let coordinate = |value: Option<f64>| AttrValue::Double(value.unwrap_or(FILL_VALUE));
    let mut global_attributes = vec![
        (
            "FormatDescription".to_string(),
            vec![text("INTERMAGNET CDF Format")],
        ),
        ("FormatVersion".into(), vec![text(FORMAT_VERSION)]),
        ("Title".into(), vec![text("Geomagnetic time series data")]),
        ("IagaCode".into(), vec![text(code)]),
        ("ElementsRecorded".into(), vec![text("XYZ")]),
        ("PublicationLevel".into(), vec![text(PUBLICATION_LEVEL)]),
        (
            "PublicationDate".into(),
            vec![AttrValue::Tt2000(tt2000_from_utc(&meta.publication_date)?)],
        ),
        (
            "ObservatoryName".into(),
            vec![or_placeholder(&meta.observatory_name, code)],
        ),
        ("Latitude".into(), vec![coordinate(meta.latitude)]),
        ("Longitude".into(), vec![coordinate(meta.longitude)]),
        ("Elevation".into(), vec![coordinate(meta.elevation_m)]),
        (
            "Institution".into(),
            vec![or_placeholder(&meta.institution, "unknown")],
        ),
        ("VectorSensOrient".into(), vec![text("XYZ")]),
        ("StandardLevel".into(), vec![text("None")]),
        ("Source".into(), vec![text("institute")]),
        // Not in the format: kept by readers as additional attributes.
        (
            "SensorID".into(),
            vec![or_placeholder(&meta.sensor_id, "LEMI025")],
        ),
    ];
    let comments: Vec<AttrValue> = meta
        .comments
        .iter()
        .filter(|c| !c.trim().is_empty())
        .map(|c| text(c))
        .collect();
    if !comments.is_empty() {
        global_attributes.push(("Comments".into(), comments));
    }

    let times = (0..day.len())
        .map(|k| {
            let time = DateTime::<Utc>::UNIX_EPOCH + TimeDelta::milliseconds(day.time_ms(k));
            tt2000_from_utc(&time)
        })
        .collect::<Result<Vec<i64>, Tt2000Error>>()?;
    let field = (-88_880.0, 88_880.0);
    // Absolute zero to the largest value the instrument's hundredths of a degree can hold.
    let temperature = (-273.15, 327.67);
    let variables = vec![
        Variable {
            name: "DataTimes".into(),
            values: Values::Tt2000(times),
            attributes: vec![],
        },
        data_variable(
            "GeomagneticFieldX",
            &day.field_nt[0],
            "Geomagnetic Field Element X",
            "nT",
            field,
            "X",
        ),
        data_variable(
            "GeomagneticFieldY",
            &day.field_nt[1],
            "Geomagnetic Field Element Y",
            "nT",
            field,
            "Y",
        ),
        data_variable(
            "GeomagneticFieldZ",
            &day.field_nt[2],
            "Geomagnetic Field Element Z",
            "nT",
            field,
            "Z",
        ),
        data_variable(
            "Temperature1",
            &day.temperature_c[0],
            "Temperature fluxgate sensor (TF)",
            "Celsius",
            temperature,
            "Temperature 1",
        ),
        data_variable(
            "Temperature2",
            &day.temperature_c[1],
            "Temperature electronics unit (TE)",
            "Celsius",
            temperature,
            "Temperature 2",
        ),
    ];
    Ok(ImagCdf {
        file_name: file_name(code, day),
        file: CdfFile {
            global_attributes,
            variables,
            leap_second_last_updated: LEAP_SECOND_LAST_UPDATED,
        },
    })
}
