//! Any of the LEMI-025's files (a [`TenHzRecording`]) to an IAGA-2002 or ImagCDF day file:
//! what `taratura convert`, the recordings API and the Compare page do with one function each.

use chrono::{DateTime, Utc};
use thiserror::Error;

use crate::convert::{Cadence, ConvertError, Converted, Provenance, filter_day, iaga_of};
use crate::convert_lemibin::Site;
use crate::imagcdf::{ImagCdf, ImagCdfError, ImagCdfMetadata, imagcdf};
use crate::ten_hz::{InputFormat, TenHzRecording};

/// Why a recording cannot become a day file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FileConvertError {
    #[error(transparent)]
    Convert(#[from] ConvertError),
    #[error(transparent)]
    ImagCdf(#[from] ImagCdfError),
}

fn provenance(recording: &TenHzRecording, site: &Site) -> Provenance {
    Provenance {
        station_code: site.station_code.clone(),
        station_name: site.station_name.clone(),
        source: site.source.clone(),
        latitude: site.latitude,
        longitude: site.longitude,
        elevation_m: site.elevation_m,
        sensor_id: recording.sensor_id(),
        instrument_station: recording.instrument_station(),
    }
}

/// The header's comments say which file the values came from.
fn name_the_source(converted: &mut Converted, format: InputFormat) {
    let from = match format {
        InputFormat::LemiBin => return,
        InputFormat::Card => "Converted from a LEMI-025 compact-flash card file",
        InputFormat::Text => "Converted from a LEMI-025 10 Hz text file",
    };
    for comment in &mut converted.header.comments {
        if comment.starts_with("Converted from a LemiBin recording") {
            *comment = format!("{from}.");
        } else if format == InputFormat::Text && comment.starts_with("X, Y, Z: full field") {
            *comment = "X, Y, Z: the text file's values along the sensor axes,".to_string();
        } else if format == InputFormat::Text && comment.starts_with("DAC bias field, nT.") {
            *comment = "nT, as written. F not recorded.".to_string();
        }
    }
}

/// The IAGA-2002 file of a recording at `cadence`.
pub fn recording_to_iaga(
    recording: &TenHzRecording,
    cadence: Cadence,
    site: &Site,
) -> Result<Converted, ConvertError> {
    let provenance = provenance(recording, site);
    // Checked before the filtering, which takes the time.
    iaga_of(&crate::convert::FilteredDay::empty(cadence), &provenance)?;
    let day = filter_day(&recording.field_samples(), &[], cadence)?;
    let mut converted = iaga_of(&day, &provenance)?;
    name_the_source(&mut converted, recording.format);
    Ok(converted)
}

/// The ImagCDF file of a recording at `cadence`, made at `publication_date`, and the
/// IAGA-2002 file of the same values (for its comments, and to compare).
pub fn recording_to_imagcdf(
    recording: &TenHzRecording,
    cadence: Cadence,
    site: &Site,
    publication_date: DateTime<Utc>,
) -> Result<(ImagCdf, Converted), FileConvertError> {
    let provenance = provenance(recording, site);
    iaga_of(&crate::convert::FilteredDay::empty(cadence), &provenance)?;
    let day = filter_day(
        &recording.field_samples(),
        &recording.temperature_samples(),
        cadence,
    )?;
    let mut converted = iaga_of(&day, &provenance)?;
    name_the_source(&mut converted, recording.format);
    let mut comments = converted.header.comments.clone();
    comments.push("Temperature1: sensor (TF), Temperature2: electronics (TE),".to_string());
    comments.push("through the same filters.".to_string());
    let meta = ImagCdfMetadata {
        iaga_code: site.station_code.clone(),
        observatory_name: site.station_name.clone(),
        institution: site.source.clone(),
        latitude: site.latitude,
        longitude: site.longitude,
        elevation_m: site.elevation_m,
        publication_date,
        sensor_id: provenance.sensor_id.clone(),
        comments,
    };
    Ok((imagcdf(&day, &meta)?, converted))
}

#[cfg(test)]
mod tests;
