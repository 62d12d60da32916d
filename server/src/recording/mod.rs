//! Recording the instrument's raw frames as MagPy/MARTAS "LemiBin" files, one per UT day of
//! reception: `<dir>/<sensor-id>_<YYYY-MM-DD>.bin`, so an observatory's MagPy tools read them
//! as they are.
//!
//! [`day_file`] opens (or resumes) the file of a day, [`recorder`] writes records to it and
//! rotates at UT midnight, [`task`] feeds a recorder from the driver's frame broadcast.

pub mod day_file;
pub mod recorder;
pub mod task;

pub use recorder::LemiBinRecorder;
pub use task::{RecordableFrame, RecordedFrame, RecorderSummary, run_recorder, spawn_recorder};
