//! Writing coefficients safely: plausibility, the 1 % rule, a backup of what the instrument
//! holds now (verified in the same stop as the write), the write, and a read-back compared bit
//! for bit.

use chrono::Utc;
use taratura_shared::api::CommandOutcome;
use taratura_shared::coefficients::Coefficients;

use super::{CommandError, instrument_id, read_coefficients};
use crate::AppState;
use crate::history::{self, SetOrigin};
use crate::instrument::{DriverCommand, DriverReply, InstrumentHandle};
use crate::storage::NewSnapshot;

/// Largest change of any coefficient accepted without `allow_large_change`: a calibration
/// moves K1 and K2 by parts in 10⁴; 1 % means a typing error or the wrong file.
pub const LARGE_CHANGE: f64 = 0.01;

pub async fn write(
    state: &AppState,
    instrument: &InstrumentHandle,
    user: &str,
    requested: &Coefficients,
    allow_large_change: bool,
    origin: SetOrigin,
) -> Result<CommandOutcome, CommandError> {
    // The instrument stores float32: compare and report what it will actually hold.
    let block = requested.to_protocol_block();
    let requested = Coefficients::from_protocol_block(block);
    let implausible = requested.check_plausible();
    if !implausible.is_empty() && !allow_large_change {
        let list: Vec<String> = implausible
            .iter()
            .map(|i| format!("{} = {}", i.key.def_name(), i.value))
            .collect();
        return Err(CommandError::Refused(format!(
            "implausible coefficient values: {}; nothing was written (send allow_large_change to force)",
            list.join(", ")
        )));
    }

    // The backup must be what the instrument holds. The driver knows the set from its last
    // read or write; the write below goes on only if the instrument still holds exactly that
    // set, checked in the same stop as the write, so the backup is never stale and acquisition
    // stops once. Without a known set, read it first (a stop of its own).
    let current = match instrument.status().coefficients {
        Some(known) => known,
        None => read_coefficients(instrument).await?,
    };
    let expected = current.to_protocol_block();
    let changes = current.diff(&requested);
    let large: Vec<String> = changes
        .iter()
        .filter(|c| c.exceeds(LARGE_CHANGE))
        .map(|c| match c.relative_change {
            Some(r) => format!("{} by {:+.3} %", c.key.def_name(), r * 100.0),
            None => format!("{} from {} to {}", c.key.def_name(), c.old, c.new),
        })
        .collect();
    if !large.is_empty() && !allow_large_change {
        return Err(CommandError::Refused(format!(
            "changes of more than 1 %: {}; nothing was written (send allow_large_change to confirm)",
            large.join(", ")
        )));
    }
    let backup_id = state
        .storage
        .save_snapshot(NewSnapshot {
            instrument: instrument_id(&instrument.status()),
            time: Utc::now(),
            user: user.to_string(),
            reason: "before write_coefficients".into(),
            coefficients: current,
        })
        .await?;

    let written = instrument
        .execute(DriverCommand::ReplaceCoefficients {
            expected,
            new: block,
        })
        .await;
    let read_back = match written {
        Ok(reply) => reply,
        Err(error) if error.wrote_nothing() => {
            // Kept, the backup would claim a set the instrument may never have held.
            if let Err(storage) = state.storage.delete_snapshot(backup_id).await {
                tracing::error!(backup_id, error = %storage, "cannot remove an unused backup");
            }
            return Err(error.into());
        }
        Err(error) => {
            let message = format!("{error}; the set held before is backup {backup_id}");
            return Err(match CommandError::from(error) {
                CommandError::NotConnected(_) => CommandError::NotConnected(message),
                CommandError::Refused(_) => CommandError::Refused(message),
                _ => CommandError::Instrument(message),
            });
        }
    };
    let read_back = match read_back {
        DriverReply::Coefficients(read_back) => read_back,
        other => {
            return Err(CommandError::Instrument(format!(
                "writing the coefficients returned {other:?} instead of the read-back"
            )));
        }
    };
    let mismatches: Vec<String> = block
        .iter()
        .zip(read_back.iter())
        .zip(taratura_shared::coefficients::CoefficientKey::ALL)
        .filter(|((wrote, read), _)| wrote.to_bits() != read.to_bits())
        .map(|((wrote, read), key)| format!("{} wrote {wrote:e} read {read:e}", key.def_name()))
        .collect();
    if !mismatches.is_empty() {
        return Err(CommandError::Instrument(format!(
            "the read-back differs from what was written: {}; the previous set is backup {backup_id}",
            mismatches.join(", ")
        )));
    }
    let read_back = Coefficients::from_protocol_block(read_back);
    history::record_set(state, instrument, &read_back, origin, user).await;
    Ok(CommandOutcome::CoefficientsWritten {
        backup_id,
        changes,
        read_back,
    })
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use taratura_shared::coefficients::Coefficients;

    use super::*;
    use crate::instrument::tests::fake::{FakeConfig, connect};
    use crate::storage::SqliteStorage;

    async fn state_with(config: FakeConfig) -> (Arc<AppState>, InstrumentHandle) {
        let storage = SqliteStorage::in_memory().await.expect("database");
        let mut state = AppState::build(None, Arc::new(storage));
        let (instrument, _received) = connect(config).await;
        state.instrument = Some(instrument.clone());
        (Arc::new(state), instrument)
    }

    // Real time: SQLite runs on its own threads, which paused time would race past.
    #[tokio::test]
    async fn a_write_refused_by_the_instrument_check_keeps_no_backup() {
        let held = FakeConfig::default().coefficients;
        // The set changes on the instrument after the server has read it.
        let (state, instrument) = state_with(FakeConfig {
            change_after_first_read: Some((12, 4.25)),
            ..FakeConfig::default()
        })
        .await;
        read_coefficients(&instrument).await.expect("first read");
        let mut requested = Coefficients::from_protocol_block(held);
        requested.k2x *= 1.0003;
        let error = write(
            &state,
            &instrument,
            "anna",
            &requested,
            true,
            SetOrigin::of_write(None),
        )
        .await
        .expect_err("the instrument holds another set");
        let message = error.to_string();
        assert!(
            message.contains("changed since they were checked"),
            "{message}"
        );
        assert!(message.contains("nothing was written"), "{message}");
        let id = instrument_id(&instrument.status());
        assert_eq!(
            state.storage.list_snapshots(&id, 10).await.expect("list"),
            vec![],
            "a backup of a set the instrument did not hold"
        );

        // Tried again, the write checks against the set now known, and keeps its backup.
        let outcome = write(
            &state,
            &instrument,
            "anna",
            &requested,
            true,
            SetOrigin::of_write(None),
        )
        .await
        .expect("second try");
        let CommandOutcome::CoefficientsWritten { backup_id, .. } = outcome else {
            panic!("unexpected outcome {outcome:?}");
        };
        let backup = state
            .storage
            .get_snapshot(backup_id)
            .await
            .expect("get")
            .expect("the backup");
        let mut changed = held;
        changed[12] = 4.25;
        assert_eq!(
            backup.coefficients,
            Coefficients::from_protocol_block(changed)
        );
        // The history has the written set, verified, as an import by anna of instrument #42
        // (the serial number asked of the instrument on the way).
        let sets = state
            .storage
            .coefficient_sets(taratura_shared::api::LEMI025, 42)
            .await
            .expect("history");
        assert_eq!(sets.len(), 1, "{sets:?}");
        assert_eq!(
            sets[0].kind,
            taratura_shared::api::CoefficientSetKind::Import
        );
        assert_eq!(sets[0].user, "anna");
        // As the instrument holds them: float32.
        assert_eq!(
            sets[0].coefficients,
            Coefficients::from_protocol_block(requested.to_protocol_block())
        );
        let found = state
            .storage
            .find_instruments(&crate::storage::InstrumentQuery::default())
            .await
            .expect("instruments");
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].serial_number, 42);
    }
}
