//! Records going into and coming out of storage.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use taratura_shared::api::{Role, UserInfo};
use taratura_shared::coefficients::Coefficients;

/// A user as stored (never with the password hash).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UserRecord {
    pub name: String,
    pub role: Role,
    pub created_at: DateTime<Utc>,
}

impl UserRecord {
    /// The API view: name and role.
    pub fn info(&self) -> UserInfo {
        UserInfo {
            name: self.name.clone(),
            role: self.role,
        }
    }
}

/// An audit-trail entry before storage gives it an id (see
/// [`taratura_shared::api::AuditEntry`] for the fields).
#[derive(Debug, Clone, PartialEq)]
pub struct NewAuditEntry {
    pub time: DateTime<Utc>,
    pub user: String,
    pub command: String,
    pub arguments: serde_json::Value,
    pub outcome: String,
    pub ok: bool,
}

/// The coefficients of an instrument as they were before a write, so they can be restored.
#[derive(Debug, Clone, PartialEq)]
pub struct NewSnapshot {
    /// Which instrument, e.g. `"station/serial"`.
    pub instrument: String,
    pub time: DateTime<Utc>,
    /// Who caused the snapshot (the operator about to write).
    pub user: String,
    /// Why, e.g. `"before write_coefficients"`.
    pub reason: String,
    pub coefficients: Coefficients,
}

/// A stored snapshot: the coefficients (exact, from JSON) and the vendor `.def` text written
/// at save time (for restoring with the vendor's tools).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoefficientSnapshot {
    pub id: i64,
    pub instrument: String,
    pub time: DateTime<Utc>,
    pub user: String,
    pub reason: String,
    pub coefficients: Coefficients,
    pub def_text: String,
}
