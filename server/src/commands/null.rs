//! The one-step null: the DAC code that brings an axis' reading to zero, from the latest frame
//! and the instrument's K1, by the shared math.

use taratura_shared::Axis;
use taratura_shared::api::CommandOutcome;
use taratura_shared::math::null::one_step_null;

use super::CommandError;
use crate::AppState;
use crate::instrument::{DriverCommand, InstrumentHandle};

/// The newest frame must be this recent: nulling from an old reading would set a DAC code for
/// a field that has moved on. Frames come once a second.
pub const MAX_FRAME_AGE: chrono::TimeDelta = chrono::TimeDelta::seconds(5);

pub async fn null_axis(
    state: &AppState,
    instrument: &InstrumentHandle,
    axis: Axis,
) -> Result<CommandOutcome, CommandError> {
    let frame = state.latest_frame().ok_or_else(|| {
        CommandError::Refused("no frame has been received yet: nothing to null".into())
    })?;
    let age = chrono::Utc::now() - frame.received_at;
    if age > MAX_FRAME_AGE {
        return Err(CommandError::Refused(format!(
            "the latest frame is {} s old (acquisition stopped or the link is down): start \
             acquisition and null again",
            age.num_seconds()
        )));
    }
    let k1 = instrument
        .status()
        .coefficients
        .map(|c| c.k1(axis))
        .ok_or_else(|| {
            CommandError::Refused(
                "the instrument's K1 is not known yet: read the coefficients first".into(),
            )
        })?;
    // The mean of the frame's ten readings: one second of data, less noisy than one sample.
    let readings = frame.frame.variations_nt();
    let reading = readings.iter().map(|r| r[axis.index()]).sum::<f64>() / readings.len() as f64;
    let from_code = i32::from(frame.frame.dac_codes[axis.index()]);
    let step = one_step_null(from_code, reading, k1, state.tolerances.measuring_range_nt)
        .map_err(|e| CommandError::Refused(format!("cannot null axis {axis}: {e}")))?;
    let code = super::dac_code(axis, step.dac)?;
    instrument
        .execute(DriverCommand::SetDac { axis, code })
        .await?;
    Ok(CommandOutcome::Nulled {
        axis,
        from_code,
        to_code: step.dac,
        reading_before_nt: reading,
        k1,
    })
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use chrono::{TimeDelta, Utc};

    use super::*;
    use crate::instrument::ReceivedFrame;
    use crate::instrument::tests::fake::{FakeConfig, connect};
    use crate::instrument::tests::support::test_frame;
    use crate::storage::SqliteStorage;

    #[tokio::test]
    async fn an_old_frame_is_not_nulled_from() {
        let storage = SqliteStorage::in_memory().await.expect("database");
        let mut state = AppState::build(None, Arc::new(storage));
        let (instrument, _received) = connect(FakeConfig::default()).await;
        state.instrument = Some(instrument.clone());
        let frame = test_frame(0, [0, 0, 0]);
        let stale = ReceivedFrame {
            raw: frame.encode(),
            frame,
            received_at: Utc::now() - TimeDelta::seconds(40),
            stats: Default::default(),
        };
        if let Ok(mut latest) = state.latest_frame.write() {
            *latest = Some(Arc::new(stale));
        }
        let error = null_axis(&state, &instrument, Axis::X)
            .await
            .expect_err("an old frame");
        let message = error.to_string();
        assert!(
            message.contains("the latest frame is 40 s old")
                && message.contains("start acquisition"),
            "{message}"
        );
    }
}
