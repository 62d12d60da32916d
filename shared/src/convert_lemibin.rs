//! A LemiBin recording (bytes, as the server writes them or as a user uploads one) to an
//! IAGA-2002 file: what the command line, the server's recordings API and the browser's
//! Compare page all do, with this one function.

use chrono::TimeDelta;
use thiserror::Error;

use crate::convert::{Cadence, ConvertError, Converted, FieldSample, Provenance, to_iaga};
use crate::protocol::{LemiBinError, LemiBinReader, TimeError};

/// Where the converted file says it was measured: the observatory, which the recording does
/// not know. The instrument's own identity comes from the recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Site {
    /// The IAGA code: three upper-case letters or digits.
    pub station_code: String,
    pub station_name: String,
    /// The institute for the header's "Source of Data".
    pub source: String,
    pub latitude: Option<f64>,
    pub longitude: Option<f64>,
    pub elevation_m: Option<f64>,
}

impl Site {
    /// A site known only by its code (the name is the code).
    pub fn coded(code: &str) -> Site {
        Site {
            station_code: code.to_string(),
            station_name: code.to_string(),
            source: "Taratura (LEMI-025 LemiBin conversion)".to_string(),
            latitude: None,
            longitude: None,
            elevation_m: None,
        }
    }
}

/// Why a LemiBin recording cannot be converted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LemiBinConvertError {
    #[error("the time shift {0} s must be a number of seconds within ±3600")]
    BadTimeShift(f64),
    #[error("not a LemiBin recording: {0}")]
    LemiBin(#[from] LemiBinError),
    #[error("the frame of {time_mark}: {source}")]
    FrameTime {
        time_mark: String,
        source: TimeError,
    },
    #[error(transparent)]
    Convert(#[from] ConvertError),
}

/// Decodes every record of `bytes`, takes each reading's full field (variation minus the DAC
/// bias, as `decode` prints `field_nt`) at its time (`time_shift_s` after the frame's GPS
/// mark), and filters the readings to `cadence`.
pub fn lemibin_to_iaga(
    bytes: &[u8],
    cadence: Cadence,
    time_shift_s: f64,
    site: &Site,
) -> Result<Converted, LemiBinConvertError> {
    if !time_shift_s.is_finite() || time_shift_s.abs() > 3600.0 {
        return Err(LemiBinConvertError::BadTimeShift(time_shift_s));
    }
    let shift = TimeDelta::nanoseconds((time_shift_s * 1e9).round() as i64);
    let reader = LemiBinReader::new(bytes)?;
    let sensor_id = reader.header().sensor_id.clone();
    let mut samples = Vec::new();
    let mut stations = std::collections::BTreeSet::new();
    for record in reader {
        let frame = record?.frame;
        stations.insert(frame.station);
        let readings = frame
            .samples(shift)
            .map_err(|source| LemiBinConvertError::FrameTime {
                time_mark: frame.time_mark.to_string(),
                source,
            })?;
        samples.extend(readings.iter().map(|sample| FieldSample {
            time: sample.time,
            field_nt: sample.field_nt,
        }));
    }
    let provenance = Provenance {
        station_code: site.station_code.clone(),
        station_name: site.station_name.clone(),
        source: site.source.clone(),
        latitude: site.latitude,
        longitude: site.longitude,
        elevation_m: site.elevation_m,
        sensor_id,
        instrument_station: match stations.len() {
            1 => stations.first().copied(),
            _ => None,
        },
    };
    Ok(to_iaga(&samples, cadence, &provenance)?)
}
