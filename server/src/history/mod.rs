//! Keeping an instrument's history as it happens: where this server is (its observatory),
//! which instrument it talks to (the serial number of the configuration answer), and every
//! coefficient set the instrument holds — read from it, or written to it and verified by
//! read-back — recorded with how it came to be, by whom, and where.
//!
//! Recording never undoes what happened on the instrument: a database error while recording
//! is logged and reported in the server log, the write it follows stays done.

pub mod certificate;
pub mod export;

use std::sync::{Mutex, RwLock};

use chrono::Utc;
use taratura_shared::api::{
    CoefficientSetKind, CoefficientSetView, LEMI025, Observatory, RecordSource, WriteOrigin,
};
use taratura_shared::coefficients::Coefficients;

use crate::AppState;
use crate::instrument::{DriverCommand, DriverReply, InstrumentHandle};
use crate::storage::{InstrumentSighting, NewCoefficientSet, StorageError};

/// The name a read made by the server itself (on connecting) is recorded under.
pub const SERVER_USER: &str = "taratura";

/// Where this server is and which instrument it talks to.
#[derive(Debug, Default)]
pub struct History {
    observatory: RwLock<Option<Observatory>>,
    serial_number: Mutex<Option<u8>>,
}

impl History {
    pub fn new(observatory: Option<Observatory>) -> History {
        History {
            observatory: RwLock::new(observatory),
            serial_number: Mutex::new(None),
        }
    }

    /// This server's observatory, if it was given (`--observatory`) or set in the page.
    pub fn observatory(&self) -> Option<Observatory> {
        self.observatory.read().ok().and_then(|o| o.clone())
    }

    pub fn set_observatory(&self, observatory: Observatory) {
        if let Ok(mut slot) = self.observatory.write() {
            *slot = Some(observatory);
        }
    }

    fn observatory_code(&self) -> Option<String> {
        self.observatory().map(|o| o.code)
    }

    /// Remembers the serial number the instrument answered (calibration start, connecting).
    pub fn remember_serial(&self, serial_number: u8) {
        if let Ok(mut slot) = self.serial_number.lock() {
            *slot = Some(serial_number);
        }
    }

    fn known_serial(&self) -> Option<u8> {
        self.serial_number.lock().ok().and_then(|s| *s)
    }
}

/// What a recorded set is and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SetOrigin {
    pub kind: CoefficientSetKind,
    pub session: Option<i64>,
    pub note: Option<String>,
}

impl SetOrigin {
    pub fn read() -> SetOrigin {
        SetOrigin {
            kind: CoefficientSetKind::Read,
            session: None,
            note: None,
        }
    }

    pub fn calibration(session: i64) -> SetOrigin {
        SetOrigin {
            kind: CoefficientSetKind::Calibration,
            session: Some(session),
            note: None,
        }
    }

    /// A write command's set: an import unless the command says otherwise.
    pub fn of_write(origin: Option<&WriteOrigin>) -> SetOrigin {
        let (kind, note) = match origin {
            None => (CoefficientSetKind::Import, None),
            Some(WriteOrigin::Import { file }) => (
                CoefficientSetKind::Import,
                file.as_ref().map(|f| format!("from {f}")),
            ),
            Some(WriteOrigin::Edit) => (
                CoefficientSetKind::Import,
                Some("edited by hand".to_string()),
            ),
            Some(WriteOrigin::Restore { backup }) => (
                CoefficientSetKind::Restore,
                Some(format!("backup {backup}")),
            ),
        };
        SetOrigin {
            kind,
            session: None,
            note,
        }
    }
}

/// The instrument's serial number: known from an earlier answer, or asked for now (0x30).
pub async fn serial_number(state: &AppState, instrument: &InstrumentHandle) -> Option<u8> {
    if let Some(known) = state.history.known_serial() {
        return Some(known);
    }
    match instrument.execute(DriverCommand::ReadConfig).await {
        Ok(DriverReply::Config { serial_number }) => {
            state.history.remember_serial(serial_number);
            Some(serial_number)
        }
        Ok(other) => {
            tracing::warn!(?other, "the configuration answer was not a configuration");
            None
        }
        Err(error) => {
            tracing::warn!(%error, "cannot read the instrument's serial number");
            None
        }
    }
}

/// Records that the instrument holds `coefficients`, with `origin`, caused by `user`. A read
/// that finds the set last recorded is not recorded again (every start reads the same set).
/// Errors are logged, not returned: what happened on the instrument stands.
pub async fn record_set(
    state: &AppState,
    instrument: &InstrumentHandle,
    coefficients: &Coefficients,
    origin: SetOrigin,
    user: &str,
) {
    if let Err(error) = try_record_set(state, instrument, coefficients, origin, user).await {
        tracing::error!(%error, "the coefficient set could not be recorded in the history");
    }
}

async fn try_record_set(
    state: &AppState,
    instrument: &InstrumentHandle,
    coefficients: &Coefficients,
    origin: SetOrigin,
    user: &str,
) -> Result<(), StorageError> {
    let Some(serial) = serial_number(state, instrument).await else {
        tracing::warn!("the instrument's serial number is unknown: its set is not in the history");
        return Ok(());
    };
    let serial = u32::from(serial);
    let time = Utc::now();
    let observatory = state.history.observatory_code();
    state
        .storage
        .instrument_seen(&InstrumentSighting {
            model: LEMI025.to_string(),
            serial_number: serial,
            station: instrument.status().station,
            observatory: observatory.clone(),
            time,
        })
        .await?;
    if origin.kind == CoefficientSetKind::Read {
        let sets = state.storage.coefficient_sets(LEMI025, serial).await?;
        if sets
            .last()
            .is_some_and(|last| same_bits(&last.coefficients, coefficients))
        {
            return Ok(());
        }
    }
    let set = NewCoefficientSet {
        id: uuid::Uuid::new_v4().to_string(),
        model: LEMI025.to_string(),
        serial_number: serial,
        time,
        kind: origin.kind,
        observatory,
        user: user.to_string(),
        session: origin.session,
        note: origin.note,
        coefficients: *coefficients,
    };
    if state.storage.save_coefficient_set(&set).await? {
        let station = instrument.status().station;
        let view = CoefficientSetView {
            id: set.id,
            time: set.time,
            kind: set.kind,
            observatory: set.observatory,
            user: set.user,
            session: set.session,
            coefficients: set.coefficients,
            note: set.note,
            source: RecordSource::Local,
        };
        crate::archive::outbox::enqueue_set(state, LEMI025, serial, station, view).await;
    }
    Ok(())
}

/// Whether the two sets are the same float32 values the instrument would hold.
fn same_bits(a: &Coefficients, b: &Coefficients) -> bool {
    a.to_protocol_block()
        .iter()
        .zip(b.to_protocol_block().iter())
        .all(|(x, y)| x.to_bits() == y.to_bits())
}
