//! Part 3 in a session: each given day the server recorded, converted at its reference's
//! cadence, compared with the reference magnetometer's IAGA-2002 file by the shared core. The
//! reports go into the session record (and so into its certificate); a day that cannot be
//! compared is refused with the reason and nothing is recorded.

use chrono::{DateTime, Utc};
use taratura_shared::api::ComparisonDay;
use taratura_shared::comparison::{
    ComparisonReport, Precision, cadence_for_reference, compare_iaga_with, record_interval_s,
};
use taratura_shared::convert_lemibin::Site;
use taratura_shared::iaga::parse_iaga;

use crate::AppState;
use crate::api::recordings::convert_recording;
use crate::error::ApiError;

/// The comparison of one day, or a 400 naming which day and what is wrong.
pub async fn compare_day(
    state: &AppState,
    which: &str,
    day: &ComparisonDay,
) -> Result<ComparisonReport, ApiError> {
    let reference = parse_iaga(day.reference_iaga.as_bytes())
        .map_err(|e| ApiError::BadRequest(format!("{which}: the reference file: {e}")))?;
    let station = reference.header.station().unwrap_or("LEM").to_string();
    let Some(cadence_s) = record_interval_s(&reference) else {
        return Err(ApiError::BadRequest(format!(
            "{which}: the reference file has fewer than two records"
        )));
    };
    let cadence = cadence_for_reference(Some(cadence_s));
    let site = if station.len() == 3 {
        Site::coded(&station)
    } else {
        Site::coded("LEM")
    };
    let candidate = convert_recording(state, day.recording.clone(), cadence, site).await?;
    compare_iaga_with(&reference, &candidate, &day.pairs, &Precision::default())
        .map_err(|e| ApiError::BadRequest(format!("{which} ({}): {e}", day.recording)))
}

/// The interval the reports cover, from the earliest start to the latest end.
pub fn interval(reports: &[&ComparisonReport]) -> Option<(DateTime<Utc>, DateTime<Utc>)> {
    let start = reports.iter().filter_map(|r| r.start).min()?;
    let end = reports.iter().filter_map(|r| r.end).max()?;
    Some((start, end))
}
