//! Persistent state: users and their logins, the audit trail, coefficients (snapshots and
//! sets), calibration sessions, the observatories and instruments, and the archive with the
//! outbox that feeds it. One trait per concern ([`UserStore`], [`AuditStore`],
//! [`CoefficientStore`], [`CalibrationStore`], [`HistoryStore`], [`ArchiveStore`],
//! [`OutboxStore`]); handlers hold an `Arc<dyn Storage>`, which is all of them.
//!
//! One implementation serves both databases: [`Store<DB>`](store::Store), the same SQL on an
//! SQLite file in the data folder ([`SqliteStorage`]) and on a PostgreSQL database
//! ([`PostgresStorage`]), with one schema (migrations in `server/migrations/` and
//! `server/migrations/postgres/`).

use macro_rules_attribute::apply;
use store::{Dialect, Store, for_every_backend};

mod archive;
mod calibration;
pub mod connect;
mod error;
mod history;
mod passwords;
mod rows;
pub mod store;
mod types;
pub mod validate;

#[cfg(test)]
pub(crate) mod tests;

pub use archive::{ArchiveToken, OutboxEntry, OutboxStatus};
pub use calibration::{CalibrationRecord, PendingAction, StoredCalibration};
pub use error::StorageError;
pub use history::{InstrumentQuery, InstrumentSighting, NewCoefficientSet};
pub use store::{
    ArchiveStore, AuditStore, CalibrationStore, CoefficientStore, HistoryStore, OutboxStore,
    PostgresStorage, SqliteStorage, UserStore,
};
pub use types::{CoefficientSnapshot, NewAuditEntry, NewSnapshot, UserRecord};

/// File name of the database inside the data folder.
pub const DATABASE_FILE: &str = "taratura.sqlite";

/// Everything the server keeps across restarts: every concern's store in one.
pub trait Storage:
    UserStore
    + AuditStore
    + CoefficientStore
    + CalibrationStore
    + HistoryStore
    + ArchiveStore
    + OutboxStore
    + 'static
{
}

#[apply(for_every_backend!)]
impl<DB: Dialect> Storage for Store<DB> {}
