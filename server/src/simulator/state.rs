//! The simulation's shared state: the model, the firmware, the faults and the reference
//! magnetometer behind one mutex, used by the device loops and the control interface. Locks
//! are short and never held across an `.await`.

use std::sync::{Mutex, MutexGuard, PoisonError};

use taratura_shared::protocol::ChecksumAlgorithm;
use tokio::sync::Notify;
use tokio::time::Instant;

use super::clock::VirtualClock;
use super::commands::{CommandReader, ReaderCounters};
use super::faults::{Fault, FaultError, FaultState};
use super::firmware::Firmware;
use super::frames::{FRAME_SEND_DELAY_S, FrameHeader, build_frame};
use super::gsm90::{ReferenceMagnetometer, format_v7_line};
use super::model::InstrumentModel;
use super::rng::SimRng;
use super::truth::{Truth, TruthError};

/// PRNG stream of the fault injector.
const FAULT_STREAM: u64 = 4;

/// A simulator that falls further behind the clock than this skips frames instead of
/// sending a burst of old ones.
const MAX_FRAME_LAG_S: f64 = 3.0;

/// Everything that changes during a simulation.
#[derive(Debug)]
pub struct SimState {
    /// The instrument's physics.
    pub model: InstrumentModel,
    /// Its firmware.
    pub firmware: Firmware,
    /// Faults of the LEMI-025 line.
    pub faults: FaultState,
    /// The GSM-90.
    pub reference: ReferenceMagnetometer,
    /// The command parser's counters of the current connection.
    pub reader: ReaderCounters,
    checksum: ChecksumAlgorithm,
}

/// When the next frame is due.
#[derive(Debug, Clone, Default)]
pub struct FrameSchedule {
    next_mark: Option<i64>,
}

/// The state and the clock, shared by every task of one simulator.
#[derive(Debug)]
pub struct SimShared {
    clock: VirtualClock,
    seed: u64,
    truth: Truth,
    state: Mutex<SimState>,
    fault_added: Notify,
    world_changed: Notify,
}

impl SimShared {
    /// A simulation powered on at the clock's current time.
    pub fn new(truth: Truth, seed: u64, clock: VirtualClock) -> Result<Self, TruthError> {
        truth.validate()?;
        let checksum = truth.checksum_algorithm()?;
        let t = clock.now_s();
        let mut model = InstrumentModel::new(&truth, seed, t);
        let firmware = Firmware::power_on(&truth, &mut model, t);
        let state = SimState {
            model,
            firmware,
            faults: FaultState::new(SimRng::derived(seed, FAULT_STREAM)),
            reference: ReferenceMagnetometer::new(&truth.reference, seed),
            reader: ReaderCounters::default(),
            checksum,
        };
        Ok(Self {
            clock,
            seed,
            truth,
            state: Mutex::new(state),
            fault_added: Notify::new(),
            world_changed: Notify::new(),
        })
    }

    /// The virtual clock.
    pub fn clock(&self) -> &VirtualClock {
        &self.clock
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The truth at start.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// Locks the state (a panic elsewhere does not make it unusable: it holds no invariant a
    /// half-done update could break badly enough to matter in a simulator).
    pub fn lock(&self) -> MutexGuard<'_, SimState> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Arms a fault and wakes the device loop.
    pub fn inject(&self, fault: Fault) -> Result<(), FaultError> {
        self.lock().faults.inject(fault, Instant::now())?;
        self.fault_added.notify_one();
        Ok(())
    }

    /// Waits until a fault is armed.
    pub async fn fault_added(&self) {
        self.fault_added.notified().await;
    }

    /// Says that what a saved state keeps (`persist`) may have changed: an instrument
    /// command was obeyed, or the sensor was moved.
    pub fn mark_changed(&self) {
        self.world_changed.notify_one();
    }

    /// Waits until [`Self::mark_changed`] (a change made while nobody waited is not lost).
    pub async fn world_changed(&self) {
        self.world_changed.notified().await;
    }

    /// Takes a requested hang-up.
    pub fn take_hang_up(&self) -> Option<f64> {
        self.lock().faults.take_hang_up()
    }

    /// Bytes received from the PC: commands obeyed; returns the bytes to send back.
    pub fn receive(&self, bytes: &[u8], reader: &mut CommandReader) -> Vec<u8> {
        let now = Instant::now();
        let mut state = self.lock();
        if !state.faults.accepts_input(bytes.len(), now) {
            // The cable is out: a command cut in half is lost with it.
            reader.clear();
            state.reader = reader.counters();
            return Vec::new();
        }
        let commands = reader.push(bytes, now);
        self.obey(&mut state, commands, reader, now)
    }

    /// Gives up a stale incomplete command; returns the answers to what follows it.
    pub fn expire_commands(&self, reader: &mut CommandReader) -> Vec<u8> {
        let now = Instant::now();
        let commands = reader.expire(now);
        let mut state = self.lock();
        self.obey(&mut state, commands, reader, now)
    }

    fn obey(
        &self,
        state: &mut SimState,
        commands: Vec<taratura_shared::protocol::Command>,
        reader: &CommandReader,
        now: Instant,
    ) -> Vec<u8> {
        let t = self.clock.at(now);
        if !commands.is_empty() {
            // Most commands change nothing that is saved; saving after each is still cheap.
            self.mark_changed();
        }
        let mut out = Vec::new();
        for command in commands {
            let SimState {
                model, firmware, ..
            } = &mut *state;
            if let Some(answer) = firmware.handle(command, model, t) {
                out.extend(answer.encode());
            }
        }
        state.reader = reader.counters();
        if out.is_empty() {
            out
        } else {
            state.faults.shape_output(&out, now)
        }
    }

    /// The wall instant the next frame is due, or `None` while acquisition is stopped.
    pub fn next_frame_at(&self, schedule: &mut FrameSchedule) -> Option<Instant> {
        let recording = self.lock().firmware.is_recording();
        if !recording {
            schedule.next_mark = None;
            return None;
        }
        let now = self.clock.now_s();
        let mark = *schedule
            .next_mark
            .get_or_insert_with(|| (now - FRAME_SEND_DELAY_S).ceil() as i64);
        Some(self.clock.wall_instant(mark as f64 + FRAME_SEND_DELAY_S))
    }

    /// The bytes of every frame now due (usually one), faults applied.
    pub fn due_frames(&self, schedule: &mut FrameSchedule) -> Vec<u8> {
        let wall_now = Instant::now();
        let now = self.clock.at(wall_now);
        let mut state = self.lock();
        let mut out = Vec::new();
        let Some(mut mark) = schedule.next_mark else {
            return out;
        };
        if !state.firmware.is_recording() {
            schedule.next_mark = None;
            return out;
        }
        let latest = (now - FRAME_SEND_DELAY_S).floor() as i64;
        if (latest - mark) as f64 > MAX_FRAME_LAG_S {
            state.firmware.count_skipped_frames((latest - mark) as u64);
            mark = latest;
        }
        while mark as f64 + FRAME_SEND_DELAY_S <= now {
            let SimState {
                model,
                firmware,
                checksum,
                ..
            } = &mut *state;
            if let Some(time_mark) = firmware.clock_time(mark as f64) {
                let header = FrameHeader {
                    time_mark,
                    mode: firmware.mode(),
                    checksum: *checksum,
                };
                out.extend_from_slice(&build_frame(model, mark, header).encode());
                firmware.count_frame();
            }
            mark += 1;
        }
        schedule.next_mark = Some(mark);
        if out.is_empty() {
            out
        } else {
            state.faults.shape_output(&out, wall_now)
        }
    }

    /// The GSM-90 line of the virtual second `second`.
    pub fn reference_line(&self, second: i64) -> String {
        let t = second as f64;
        let mut state = self.lock();
        let SimState {
            model, reference, ..
        } = &mut *state;
        let f = reference.reading_nt(model, t);
        format_v7_line(t, f, reference.quality())
    }
}
