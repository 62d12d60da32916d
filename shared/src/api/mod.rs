//! Types exchanged between the server and the browser (JSON over HTTP and WebSocket). Both
//! sides compile these same definitions, so a field renamed here is renamed everywhere.

pub mod audit;
pub mod calibration;
pub mod command;
pub mod control;
pub mod health;
pub mod history;
pub mod instrument;
pub mod live;
pub mod recording;
pub mod session;
pub mod user;

pub use audit::AuditEntry;
pub use calibration::{
    BusyView, CalibrationAction, CalibrationEventView, CalibrationStatus, CalibrationSummary,
    CalibrationView, ComparisonDay, InstrumentIdentity, StartCalibration, VectorCalibrationRequest,
};
pub use command::{CommandOutcome, CommandRequest, InstrumentCommand};
pub use control::{ControlStatus, TakeControl};
pub use health::{Health, k1_check_value};
pub use history::{
    ArchiveItem, ArchiveReceipt, ArchiveStatus, CoefficientSetKind, CoefficientSetView,
    InstrumentSummary, LEMI025, Observatory, RecordSource, WriteOrigin, trend_ppm,
};
pub use instrument::{FrameCounters, InstrumentStatus, LinkState};
pub use live::{LiveFrame, LiveMessage, LiveSample, ReferenceReading, ReferenceSource};
pub use recording::{RecordedDay, RecordingStatus};
pub use session::{CalibrationSession, SessionState};
pub use user::{LoginRequest, Role, UserInfo};
