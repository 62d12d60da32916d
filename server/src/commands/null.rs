//! The one-step null: the DAC code that brings an axis' reading to zero, from the latest frame
//! and the instrument's K1, by the shared math.

use taratura_shared::Axis;
use taratura_shared::api::CommandOutcome;
use taratura_shared::math::null::one_step_null;

use super::CommandError;
use crate::AppState;
use crate::instrument::{DriverCommand, InstrumentHandle};

pub async fn null_axis(
    state: &AppState,
    instrument: &InstrumentHandle,
    axis: Axis,
) -> Result<CommandOutcome, CommandError> {
    let frame = state.latest_frame().ok_or_else(|| {
        CommandError::Refused("no frame has been received yet: nothing to null".into())
    })?;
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
