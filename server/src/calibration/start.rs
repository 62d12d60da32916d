//! Starting a session: the instrument's identity and coefficients, read afresh from the
//! instrument itself, and the procedure configured from the request.

use std::sync::Arc;

use chrono::Utc;
use taratura_shared::api::{CalibrationStatus, InstrumentIdentity, StartCalibration};
use taratura_shared::procedure::{PerAxis, Procedure, ProcedureConfig, VectorConfig};
use taratura_shared::settings::Tolerances;

use super::actions;
use super::session::ActiveSession;
use crate::AppState;
use crate::commands::{CommandError, read_coefficients};
use crate::error::ApiError;
use crate::instrument::{DriverCommand, DriverReply};
use crate::storage::{CalibrationRecord, StorageError, StoredCalibration};

/// The report's tolerances with the request's keys laid over them; an unknown key or a value
/// of the wrong type is refused, naming it.
pub fn tolerances_from(
    partial: Option<&serde_json::Map<String, serde_json::Value>>,
) -> Result<Tolerances, ApiError> {
    let Some(partial) = partial else {
        return Ok(Tolerances::default());
    };
    let mut merged = match serde_json::to_value(Tolerances::default()) {
        Ok(serde_json::Value::Object(map)) => map,
        _ => {
            return Err(ApiError::Internal(anyhow::anyhow!(
                "tolerances are not an object"
            )));
        }
    };
    for (key, value) in partial {
        if !merged.contains_key(key) {
            let known: Vec<&String> = merged.keys().collect();
            return Err(ApiError::BadRequest(format!(
                "unknown tolerance '{key}'; the tolerances are {known:?}"
            )));
        }
        merged.insert(key.clone(), value.clone());
    }
    serde_json::from_value(serde_json::Value::Object(merged))
        .map_err(|e| ApiError::BadRequest(format!("invalid tolerances: {e}")))
}

/// Starts a session for `operator` (who holds control: the caller checks).
pub async fn start(
    state: &Arc<AppState>,
    operator: &str,
    request: StartCalibration,
) -> Result<Arc<ActiveSession>, ApiError> {
    let instrument = state.instrument()?;
    if let Some(active) = state.calibrations.all().first() {
        return Err(ApiError::Conflict(format!(
            "calibration session {} is active on this instrument: finish or abort it first",
            active.id
        )));
    }
    let status = instrument.status();
    if !status.recording {
        return Err(ApiError::Unavailable(
            "the instrument is not streaming (acquisition stopped or the link is down): start \
             acquisition first"
                .into(),
        ));
    }
    let tolerances = tolerances_from(request.tolerances.as_ref())?;
    // Before the coefficients are read: reading stops acquisition, and the firmware
    // auto-compensates when it starts again.
    let dac_at_start = status
        .dac
        .ok_or_else(|| ApiError::Unavailable("no frame received yet: DAC codes unknown".into()))?;

    let serial_number = match instrument.execute(DriverCommand::ReadConfig).await {
        Ok(DriverReply::Config { serial_number }) => {
            state.history.remember_serial(serial_number);
            Some(serial_number)
        }
        Ok(_) => None,
        Err(error) => return Err(CommandError::from(error).into()),
    };
    let coefficients = read_coefficients(instrument).await?;
    let identity = InstrumentIdentity {
        model: "LEMI-025".into(),
        serial_number,
        station: instrument.status().station.or(status.station),
        port: instrument.port(),
    };

    let mut config = ProcedureConfig::new(
        PerAxis::from_fn(|axis| coefficients.k1(axis)),
        PerAxis::from_fn(|axis| coefficients.k2(axis)),
    );
    config.tolerances = tolerances;
    if let Some(order) = request.k1_axes {
        config.k1_axis_order = order;
    }
    if let Some(order) = request.k2_axes {
        config.k2_axis_order = order;
    }
    config.site_difference = request.site_difference;
    if let Some(check) = request.check_field_before_start {
        config.check_field_before_start = check;
    }
    if let Some(comparison) = request.comparison {
        config.comparison = comparison;
    }
    if let Some(vector) = request.vector_calibration {
        config.vector = Some(VectorConfig {
            orientations: vector.orientations,
            coefficients: Some(coefficients),
        });
    }
    let procedure = Procedure::new(config)
        .map_err(|e| ApiError::BadRequest(format!("invalid session: {e}")))?;

    let record = CalibrationRecord {
        status: CalibrationStatus::Active,
        instrument: identity,
        operator: operator.to_string(),
        started: Utc::now(),
        finished: None,
        note: request.note,
        procedure,
        coefficients_before: coefficients,
        coefficients_now: coefficients,
        dac_at_start,
        restore_dac: request.restore_dac.unwrap_or(true),
        expected_dac: None,
        pending: None,
        observatory: state.history.observatory().map(|o| o.code),
        uuid: Some(uuid::Uuid::new_v4().to_string()),
        reference_instrument: state
            .reference
            .recent(1)
            .first()
            .map(|r| reference_name(r.source)),
    };
    let id = match state.storage.create_calibration(&record).await {
        Ok(id) => id,
        Err(StorageError::ActiveCalibration { instrument, id }) => {
            return Err(ApiError::Conflict(format!(
                "{instrument} already has an active calibration: session {id}"
            )));
        }
        Err(other) => return Err(other.into()),
    };
    let session = ActiveSession::new(
        state.clone(),
        StoredCalibration {
            id,
            record,
            entries: Vec::new(),
        },
    );
    state.calibrations.insert(session.clone());
    super::session::spawn_ticker(session.clone());
    tracing::info!(session = id, operator, "calibration session started");
    session.publish().await;
    actions::after_change(&session, operator).await;
    Ok(session)
}

/// The reference magnetometer in words, for the session record and its certificate.
fn reference_name(source: taratura_shared::api::ReferenceSource) -> String {
    use taratura_shared::api::ReferenceSource;
    match source {
        ReferenceSource::Gsm90 => "GEM GSM-90 Overhauser (serial line)",
        ReferenceSource::Gsm19 => "GEM GSM-19 Overhauser (serial line)",
        ReferenceSource::Iaga => "total field F of an uploaded IAGA-2002 file",
        ReferenceSource::Manual => "readings typed in by the operator",
    }
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partial_tolerances_keep_the_other_defaults_and_name_unknown_keys() {
        let partial = serde_json::json!({"reading_window_s": 20.0, "settling_s": 5});
        let t = tolerances_from(partial.as_object()).expect("valid");
        assert_eq!(t.reading_window_s, 20.0);
        assert_eq!(t.settling_s, 5.0);
        assert_eq!(t.null_max_nt, 1.0);

        let typo = serde_json::json!({"settle_s": 5});
        let err = tolerances_from(typo.as_object()).expect_err("unknown key");
        assert!(
            err.to_string().contains("unknown tolerance 'settle_s'"),
            "{err}"
        );

        let wrong = serde_json::json!({"k2_step_codes": "many"});
        let err = tolerances_from(wrong.as_object()).expect_err("wrong type");
        assert!(err.to_string().contains("invalid tolerances"), "{err}");
    }
}
