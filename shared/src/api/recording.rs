//! The raw-stream recording's health, for the operator to see that the LemiBin files are
//! being written (a full disk must not go unnoticed until the data are needed).

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

/// What the recorder has done since the server started.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RecordingStatus {
    /// The file being written, once a frame has been recorded.
    pub file: Option<String>,
    /// Frames written.
    pub recorded: u64,
    /// Frames the recorder fell too far behind to receive (gaps in the recording).
    pub lost: u64,
    /// Frames that could not be written.
    pub failed: u64,
    /// Whether the last frame failed to be written: recording is not working now.
    pub failing: bool,
    /// The last write error and when it happened.
    pub last_error: Option<String>,
    pub last_error_at: Option<DateTime<Utc>>,
}

/// One LemiBin day file the server has recorded (`GET /api/recordings`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordedDay {
    /// The file name, as `GET /api/recordings/{name}/iaga2002` takes it.
    pub name: String,
    /// The UT day it holds (from the name).
    pub date: chrono::NaiveDate,
    /// Its size; a full 10 Hz day is about 15 MB.
    pub bytes: u64,
    /// Whether the recorder is writing it now (today's file).
    pub recording: bool,
}
