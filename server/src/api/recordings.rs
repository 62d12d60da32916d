//! The server's LemiBin day files, for part 3's comparison:
//!
//! - `GET /api/recordings` — the recorded days, newest first;
//! - `GET /api/recordings/{name}/iaga2002?cadence=1s|1min&station=CODE` — one day converted to
//!   IAGA-2002 with the same filters as `taratura convert` (INTERMAGNET Gaussian), as text;
//! - `GET /api/recordings/{name}/imagcdf?cadence=1s|1min&station=CODE` — the same values as
//!   ImagCDF 1.3 (`application/x-cdf`, named by the standard in `Content-Disposition`), the
//!   observatory this server is at (`--observatory`) in its attributes where known.
//!
//! Readable by every logged-in user. Only names the listing gives are served: a name is never
//! turned into a path it was not listed under.

use std::path::Path as FsPath;
use std::sync::Arc;

use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::{Json, Router};
use chrono::NaiveDate;
use serde::Deserialize;
use taratura_shared::api::RecordedDay;
use taratura_shared::convert::Cadence;
use taratura_shared::convert_file::recording_to_imagcdf;
use taratura_shared::convert_lemibin::{Site, lemibin_to_iaga};
use taratura_shared::iaga::{IagaFile, write_iaga};
use taratura_shared::protocol::{DEFAULT_TIME_SHIFT, LemiBinHeader, RECORD_LEN};
use taratura_shared::ten_hz::{InputFormat, TenHzRecording};

use crate::AppState;
use crate::auth::CurrentUser;
use crate::error::ApiError;

pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/recordings", get(list))
        .route("/recordings/{name}/iaga2002", get(iaga2002))
        .route("/recordings/{name}/imagcdf", get(imagcdf))
}

fn recordings_dir(state: &AppState) -> Result<&FsPath, ApiError> {
    state.recordings_dir.as_deref().ok_or_else(|| {
        ApiError::NotFound(
            "the raw stream is not recorded on this server (started with --no-record or \
             without an instrument)"
                .into(),
        )
    })
}

/// The day of a MARTAS file name `<sensor-id>_<YYYY-MM-DD>[_n].bin`.
fn day_of(name: &str) -> Option<NaiveDate> {
    let stem = name.strip_suffix(".bin")?;
    // The date is the first `_`-separated part that parses, from the end (a suffix `_n` may
    // follow it; sensor ids hold `_` too).
    stem.rsplit('_')
        .take(2)
        .find_map(|part| NaiveDate::parse_from_str(part, "%Y-%m-%d").ok())
}

fn list_days(dir: &FsPath, current: Option<&str>) -> std::io::Result<Vec<RecordedDay>> {
    let mut days = Vec::new();
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        // Nothing recorded yet.
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => return Ok(days),
        Err(error) => return Err(error),
    };
    for entry in entries {
        let entry = entry?;
        let Ok(name) = entry.file_name().into_string() else {
            continue;
        };
        let Some(date) = day_of(&name) else { continue };
        let meta = entry.metadata()?;
        if !meta.is_file() {
            continue;
        }
        days.push(RecordedDay {
            recording: current.is_some_and(|c| c.ends_with(&name)),
            name,
            date,
            bytes: meta.len(),
        });
    }
    days.sort_by(|a, b| b.date.cmp(&a.date).then_with(|| b.name.cmp(&a.name)));
    Ok(days)
}

fn current_file(state: &AppState) -> Option<String> {
    state
        .recording
        .as_ref()
        .and_then(|r| r.borrow().file.clone())
}

async fn list(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
) -> Result<Json<Vec<RecordedDay>>, ApiError> {
    let dir = recordings_dir(&state)?.to_path_buf();
    let current = current_file(&state);
    let days = tokio::task::spawn_blocking(move || list_days(&dir, current.as_deref()))
        .await
        .map_err(|e| ApiError::Internal(e.into()))?
        .map_err(|e| ApiError::Internal(anyhow::Error::new(e).context("listing the recordings")))?;
    Ok(Json(days))
}

#[derive(Debug, Deserialize)]
struct ConvertQuery {
    /// `1s` or `1min`.
    cadence: String,
    /// The observatory's IAGA code for the header.
    station: Option<String>,
}

async fn iaga2002(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Path(name): Path<String>,
    query: Result<Query<ConvertQuery>, QueryRejection>,
) -> Result<impl IntoResponse, ApiError> {
    let Query(query) = query.map_err(|err| ApiError::BadRequest(err.body_text()))?;
    let cadence = cadence_of(&query.cadence)?;
    let site = Site::coded(query.station.as_deref().unwrap_or("LEM"));
    let converted = convert_recording(&state, name, cadence, site).await?;
    let text = write_iaga(&converted.header, &converted.records)
        .map_err(|e| ApiError::Internal(anyhow::Error::new(e).context("writing IAGA-2002")))?;
    Ok(([(header::CONTENT_TYPE, "text/plain; charset=utf-8")], text))
}

fn cadence_of(text: &str) -> Result<Cadence, ApiError> {
    match text {
        "1s" => Ok(Cadence::Second),
        "1min" => Ok(Cadence::Minute),
        other => Err(ApiError::BadRequest(format!(
            "cadence {other:?}: give 1s or 1min"
        ))),
    }
}

async fn imagcdf(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Path(name): Path<String>,
    query: Result<Query<ConvertQuery>, QueryRejection>,
) -> Result<impl IntoResponse, ApiError> {
    let Query(query) = query.map_err(|err| ApiError::BadRequest(err.body_text()))?;
    let cadence = cadence_of(&query.cadence)?;
    // This server's observatory where it is known and `station` does not name another.
    let station = query.station.as_deref();
    let site = match state
        .history
        .observatory()
        .filter(|o| station.is_none_or(|code| code == o.code))
    {
        Some(o) => Site {
            source: Site::coded(&o.code).source,
            station_code: o.code,
            station_name: o.name,
            latitude: o.latitude,
            longitude: o.longitude,
            elevation_m: o.elevation_m,
        },
        None => Site::coded(station.unwrap_or("LEM")),
    };
    let dir = recordings_dir(&state)?.to_path_buf();
    let current = current_file(&state);
    let (file_name, bytes) = tokio::task::spawn_blocking(move || {
        let (day, bytes) = read_listed(&dir, current.as_deref(), &name)?;
        let time_shift_s = DEFAULT_TIME_SHIFT.num_milliseconds() as f64 / 1000.0;
        let bad = |e: String| ApiError::BadRequest(format!("{}: {e}", day.name));
        let recording = TenHzRecording::read(&bytes, InputFormat::LemiBin, time_shift_s)
            .map_err(|e| bad(e.to_string()))?;
        let (cdf, _) = recording_to_imagcdf(&recording, cadence, &site, chrono::Utc::now())
            .map_err(|e| bad(e.to_string()))?;
        let bytes = cdf
            .to_bytes()
            .map_err(|e| ApiError::Internal(anyhow::Error::new(e).context("writing ImagCDF")))?;
        Ok::<_, ApiError>((cdf.file_name, bytes))
    })
    .await
    .map_err(|e| ApiError::Internal(e.into()))??;
    Ok((
        [
            (header::CONTENT_TYPE, "application/x-cdf".to_string()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{file_name}\""),
            ),
        ],
        bytes,
    ))
}

/// The bytes of the listed day `name` (whole records only, for the file being written); a
/// name that is not listed is 404.
fn read_listed(
    dir: &FsPath,
    current: Option<&str>,
    name: &str,
) -> Result<(RecordedDay, Vec<u8>), ApiError> {
    let days = list_days(dir, current)
        .map_err(|e| ApiError::Internal(anyhow::Error::new(e).context("listing the recordings")))?;
    // Only a listed name becomes a path.
    let Some(day) = days.into_iter().find(|d| d.name == name) else {
        return Err(ApiError::NotFound(format!("no recording named {name:?}")));
    };
    let mut bytes = std::fs::read(dir.join(&day.name))
        .map_err(|e| ApiError::Internal(anyhow::Error::new(e).context("reading a recording")))?;
    if day.recording {
        // The file being written may end inside a record: convert the whole ones.
        whole_records(&mut bytes);
    }
    Ok((day, bytes))
}

/// The recorded day `name` converted at `cadence`: what the API serves and what a session's
/// comparison step compares. A name that is not listed is 404; a recording that cannot be
/// converted is 400 naming the file and why.
pub(crate) async fn convert_recording(
    state: &AppState,
    name: String,
    cadence: Cadence,
    site: Site,
) -> Result<IagaFile, ApiError> {
    let dir = recordings_dir(state)?.to_path_buf();
    let current = current_file(state);
    tokio::task::spawn_blocking(move || -> Result<IagaFile, ApiError> {
        let (day, bytes) = read_listed(&dir, current.as_deref(), &name)?;
        let time_shift_s = DEFAULT_TIME_SHIFT.num_milliseconds() as f64 / 1000.0;
        let converted = lemibin_to_iaga(&bytes, cadence, time_shift_s, &site)
            .map_err(|e| ApiError::BadRequest(format!("{}: {e}", day.name)))?;
        Ok(IagaFile {
            header: converted.header,
            records: converted.records,
        })
    })
    .await
    .map_err(|e| ApiError::Internal(e.into()))?
}

/// Cuts a LemiBin file being written after its last whole record.
fn whole_records(bytes: &mut Vec<u8>) {
    if let Ok((_, header_len)) = LemiBinHeader::parse(bytes) {
        let records = bytes.len().saturating_sub(header_len) / RECORD_LEN;
        bytes.truncate(header_len + records * RECORD_LEN);
    }
}

#[cfg(test)]
mod imagcdf_tests;

#[cfg(test)]
mod tests {
    use super::day_of;
    use chrono::NaiveDate;

    #[test]
    fn the_day_comes_from_the_martas_name() {
        let day = NaiveDate::from_ymd_opt(2026, 12, 16);
        assert_eq!(day_of("LEMI025_22_0003_2026-12-16.bin"), day);
        assert_eq!(day_of("LEMI025_22_0003_2026-12-16_2.bin"), day);
        assert_eq!(day_of("LEMI025_22_0003_2026-12-16.txt"), None);
        assert_eq!(day_of("notes.bin"), None);
    }
}
