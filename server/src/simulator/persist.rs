//! The simulated world kept across a restart of the process that simulates it.
//!
//! A real LEMI-025 does not notice that the server crashed: its coefficients stay in its
//! flash, its DACs keep their codes, acquisition goes on, the sensor stays as it was mounted
//! and time goes on. So that crash tests (`kill -9` in the middle of a calibration, restart
//! with the same data folder) test a server against such an instrument, and not against a
//! world that reset itself, the simulator writes what an instrument would keep to a file
//! ([`SavedWorld`], JSON) and resumes from it on the next start ([`load`]).
//!
//! Kept: the stored coefficients, the DAC channels (steps still settling included), whether
//! acquisition runs, the acquisition mode, the instrument clock's offset, the sensor's
//! orientation (preset label and exact rotation, hand errors and brass-screw tilts in it), and
//! a simulation time the clock never goes back past. Not kept: faults and storms (training
//! events of one run), the counters and the command log (diagnostics of one run), the random
//! streams (a resumed run is not the same run).
//!
//! Written atomically (temporary file, fsync, rename, fsync of the folder) by [`keep_saved`]
//! whenever the world may have changed and at least every [`SAVE_PERIOD`]. A file that does
//! not parse or holds impossible values is set aside as `<name>.corrupt` with a warning, and
//! the simulation starts fresh: a damaged file must not keep the server from starting.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use taratura_shared::coefficients::Coefficients;
use taratura_shared::protocol::AcquisitionMode;
use tokio::time::MissedTickBehavior;
use tokio_util::sync::CancellationToken;

use super::clock::utc_of;
use super::orientation::{Orientation, OrientationPreset};
use super::settling::DacChannel;
use super::state::{SimShared, SimState};
use super::truth::Truth;

/// The layout version written in [`SavedWorld::format`].
pub const STATE_FORMAT: u32 = 1;

/// Longest time between two saves while running (wall clock).
pub const SAVE_PERIOD: Duration = Duration::from_secs(1);

/// While running, the saved time is this many save periods (of simulation time at the
/// current rate) ahead of the clock: the frames sent between the last save and a crash are
/// then dated before the time the next run resumes at, even at `--sim-rate 20`.
const RESUME_MARGIN_PERIODS: f64 = 2.0;

/// Suffix of a file set aside because it could not be used.
pub const CORRUPT_SUFFIX: &str = "corrupt";

/// What the state file holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedWorld {
    /// [`STATE_FORMAT`].
    pub format: u32,
    /// SHA-256 (hex) of the truth as JSON ([`truth_fingerprint`]): a saved world belongs to
    /// the instrument and site it was simulated with.
    pub truth_sha256: String,
    /// The clock resumes no earlier than this: on a clean stop the time it stopped at; while
    /// running a little ahead of the clock (see [`RESUME_MARGIN_PERIODS`]).
    pub simulation_time: DateTime<Utc>,
    pub instrument: SavedInstrument,
    pub sensor: SavedSensor,
}

/// What the instrument keeps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedInstrument {
    /// Acquisition runs.
    pub recording: bool,
    /// Acquisition mode byte (1 FLASH, 2 PC, 3 both).
    pub acquisition_mode: u8,
    /// Instrument clock − true time (s), as set by "set time".
    pub clock_offset_s: i64,
    /// The coefficients in its flash.
    pub stored_coefficients: Coefficients,
    /// X, Y, Z compensation DACs.
    pub dacs: [DacChannel; 3],
}

/// Where the sensor is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedSensor {
    /// The preset last set, unless the sensor was turned since.
    pub preset: Option<OrientationPreset>,
    /// Body → NED rotation matrix (rows), exactly.
    pub matrix: [[f64; 3]; 3],
}

/// A saved world that passed its checks, ready to put back ([`Self::apply`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ResumedWorld {
    /// [`SavedWorld::simulation_time`].
    pub simulation_time: DateTime<Utc>,
    recording: bool,
    mode: AcquisitionMode,
    clock_offset_s: i64,
    stored: Coefficients,
    dacs: [DacChannel; 3],
    orientation: Orientation,
}

/// What [`load`] found.
#[derive(Debug, Clone, PartialEq)]
pub enum Loaded {
    /// No file: a first start.
    Missing,
    /// A usable saved world.
    Resumed(Box<ResumedWorld>),
    /// A world of another truth: ignored (and overwritten by this run).
    OtherTruth,
    /// A file that could not be used, set aside as `<name>.corrupt`; the reason.
    Corrupt(String),
    /// A file that could not be read at all; the reason.
    Unreadable(String),
}

impl Loaded {
    /// The world to resume, if any.
    pub fn into_resumed(self) -> Option<ResumedWorld> {
        match self {
            Loaded::Resumed(world) => Some(*world),
            _ => None,
        }
    }
}

/// The time the clock starts at: `start`, or the saved time if that is later, so that
/// simulated time never runs backwards across a restart (at a rate above 1 the simulation
/// runs ahead of the wall clock, and readings dated before recorded ones would confuse the
/// server).
pub fn resume_time(resumed: Option<&ResumedWorld>, start: DateTime<Utc>) -> DateTime<Utc> {
    match resumed {
        Some(world) if world.simulation_time > start => world.simulation_time,
        _ => start,
    }
}

/// SHA-256 (hex) of the truth serialised as JSON.
pub fn truth_fingerprint(truth: &Truth) -> String {
    // Serialising plain numbers and strings cannot fail; the debug form is a stable enough
    // fallback should it ever.
    let bytes = serde_json::to_vec(truth).unwrap_or_else(|_| format!("{truth:?}").into_bytes());
    Sha256::digest(&bytes)
        .iter()
        .map(|byte| format!("{byte:02x}"))
        .collect()
}

impl SavedWorld {
    /// The world of `state` now, to resume no earlier than `simulation_s` (Unix s).
    pub fn capture(state: &SimState, truth_sha256: String, simulation_s: f64) -> Self {
        let orientation = state.model.orientation();
        Self {
            format: STATE_FORMAT,
            truth_sha256,
            simulation_time: utc_of(simulation_s),
            instrument: SavedInstrument {
                recording: state.firmware.is_recording(),
                acquisition_mode: state.firmware.mode().byte(),
                clock_offset_s: state.firmware.clock_offset_s(),
                stored_coefficients: *state.model.stored(),
                dacs: state.model.dac_channels().clone(),
            },
            sensor: SavedSensor {
                preset: orientation.preset(),
                matrix: orientation.matrix(),
            },
        }
    }

    /// The world to resume, or what makes it impossible (values no simulator writes).
    pub fn check(self) -> Result<ResumedWorld, String> {
        if self.format != STATE_FORMAT {
            return Err(format!(
                "format is {}; this simulator reads format {STATE_FORMAT}",
                self.format
            ));
        }
        let instrument = self.instrument;
        let mode = AcquisitionMode::from_byte(instrument.acquisition_mode).ok_or_else(|| {
            format!(
                "instrument.acquisition_mode is {}; expected 1, 2 or 3",
                instrument.acquisition_mode
            )
        })?;
        if let Some(axis) = instrument.dacs.iter().position(|dac| !dac.is_consistent()) {
            return Err(format!(
                "instrument.dacs[{axis}]: its steps do not add up to its code"
            ));
        }
        if let Some(index) = instrument
            .stored_coefficients
            .values()
            .iter()
            .position(|value| !value.is_finite())
        {
            return Err(format!(
                "instrument.stored_coefficients: value {} of 20 is not a finite number",
                index + 1
            ));
        }
        let orientation = Orientation::from_matrix(self.sensor.matrix, self.sensor.preset)
            .map_err(|error| format!("sensor.{error}"))?;
        Ok(ResumedWorld {
            simulation_time: self.simulation_time,
            recording: instrument.recording,
            mode,
            clock_offset_s: instrument.clock_offset_s,
            stored: instrument.stored_coefficients,
            dacs: instrument.dacs,
            orientation,
        })
    }
}

impl ResumedWorld {
    /// Puts the world back into a freshly built simulation.
    pub fn apply(self, state: &mut SimState) {
        state.model.resume(self.stored, self.dacs, self.orientation);
        state
            .firmware
            .resume(self.recording, self.mode, self.clock_offset_s);
    }
}

/// Reads the state file for a simulation of `truth`. Whatever is wrong is logged as a
/// warning naming the file; only [`Loaded::Resumed`] resumes anything.
pub fn load(path: &Path, truth: &Truth) -> Loaded {
    let text = match fs::read(path) {
        Ok(text) => text,
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => return Loaded::Missing,
        Err(error) => {
            tracing::warn!(
                file = %path.display(), %error,
                "cannot read the simulator's saved state; starting fresh"
            );
            return Loaded::Unreadable(error.to_string());
        }
    };
    let saved = match serde_json::from_slice::<SavedWorld>(&text) {
        Ok(saved) => saved,
        Err(error) => return set_aside(path, format!("not a saved simulator state: {error}")),
    };
    if saved.truth_sha256 != truth_fingerprint(truth) {
        tracing::warn!(
            file = %path.display(),
            "the simulator's saved state was written for another truth; starting fresh"
        );
        return Loaded::OtherTruth;
    }
    match saved.check() {
        Ok(world) => {
            tracing::info!(
                file = %path.display(),
                simulation_time = %world.simulation_time,
                "simulator resumes from its saved state"
            );
            Loaded::Resumed(Box::new(world))
        }
        Err(reason) => set_aside(path, reason),
    }
}

/// Moves an unusable state file to `<name>.corrupt` (so that it can be looked at, and the
/// next save does not overwrite it) and says so.
fn set_aside(path: &Path, reason: String) -> Loaded {
    let kept = sibling(path, CORRUPT_SUFFIX);
    match fs::rename(path, &kept) {
        Ok(()) => tracing::warn!(
            file = %path.display(), kept = %kept.display(), %reason,
            "the simulator's saved state is corrupt; kept a copy and starting fresh"
        ),
        Err(error) => tracing::warn!(
            file = %path.display(), %reason, %error,
            "the simulator's saved state is corrupt and could not be set aside; starting fresh"
        ),
    }
    Loaded::Corrupt(reason)
}

/// `path` with `.suffix` appended to its file name.
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_owned();
    name.push(".");
    name.push(suffix);
    path.with_file_name(name)
}

/// Writes the file so that a crash at any moment leaves either the old or the new content:
/// a temporary file beside it, flushed to disk, renamed over it, the folder flushed too.
pub fn write_atomically(path: &Path, world: &SavedWorld) -> std::io::Result<()> {
    let mut text = serde_json::to_vec_pretty(world)?;
    text.push(b'\n');
    let folder = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    fs::create_dir_all(folder)?;
    let temporary = sibling(path, "tmp");
    {
        let mut file = File::create(&temporary)?;
        file.write_all(&text)?;
        file.sync_all()?;
    }
    fs::rename(&temporary, path)?;
    // The rename is an entry of the folder: without this a power cut could undo it.
    File::open(folder)?.sync_all()
}

/// Saves the world to `path` at once, whenever it may have changed, at least every
/// [`SAVE_PERIOD`], and a last time (at the exact time) when cancelled.
pub async fn keep_saved(shared: Arc<SimShared>, path: PathBuf, cancel: CancellationToken) {
    let fingerprint = truth_fingerprint(shared.truth());
    let mut ticks = tokio::time::interval(SAVE_PERIOD);
    ticks.set_missed_tick_behavior(MissedTickBehavior::Delay);
    let mut failing = false;
    loop {
        let stopping = tokio::select! {
            biased;
            () = cancel.cancelled() => true,
            () = shared.world_changed() => false,
            _ = ticks.tick() => false,
        };
        let clock = shared.clock();
        let ahead_s = if stopping {
            0.0
        } else {
            RESUME_MARGIN_PERIODS * SAVE_PERIOD.as_secs_f64() * clock.rate()
        };
        let world =
            SavedWorld::capture(&shared.lock(), fingerprint.clone(), clock.now_s() + ahead_s);
        let target = path.clone();
        // fsync can take a while: not on the runtime's threads.
        let written = tokio::task::spawn_blocking(move || write_atomically(&target, &world))
            .await
            .unwrap_or_else(|join| Err(std::io::Error::other(join.to_string())));
        match written {
            Ok(()) if failing => {
                failing = false;
                tracing::info!(file = %path.display(), "simulator state saved again");
            }
            Ok(()) => {}
            // Once per failing stretch, not every second.
            Err(error) if !failing => {
                failing = true;
                tracing::warn!(
                    file = %path.display(), %error,
                    "cannot save the simulator's state; a restart would start it fresh"
                );
            }
            Err(_) => {}
        }
        if stopping {
            break;
        }
    }
}

#[cfg(test)]
#[path = "persist_tests.rs"]
mod tests;
