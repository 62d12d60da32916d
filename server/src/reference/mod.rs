//! The reference magnetometer: the scalar total field F measured on a pillar beside the
//! LEMI-025, which every reference window of the procedure averages.
//!
//! Sources: a GSM-90/GSM-19 on a serial line ([`serial`]), an uploaded IAGA-2002 file with an F
//! column ([`iaga`]), readings typed in by the operator ([`manual`]). All feed one
//! [`ReferenceStore`].

pub mod iaga;
pub mod journal;
pub mod line_codec;
pub mod manual;
pub mod serial;
pub mod store;

pub use iaga::{IagaReference, IagaReferenceError, readings_from_iaga};
pub use journal::ReferenceJournal;
pub use manual::{ManualReadingError, manual_reading};
pub use serial::{
    ReferenceSerialConfig, ReferenceSerialHandle, ReferenceSerialStats, reading_from_line,
    spawn_reference_serial,
};
pub use store::{Clock, ReadingRefused, ReferenceStore};
