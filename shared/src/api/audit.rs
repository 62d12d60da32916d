//! The audit trail: every instrument command, who sent it, and what happened.

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AuditEntry {
    pub id: i64,
    pub time: DateTime<Utc>,
    pub user: String,
    /// [`super::InstrumentCommand::name`].
    pub command: String,
    /// The command's arguments as sent.
    pub arguments: serde_json::Value,
    /// `ok`, or the error message.
    pub outcome: String,
    pub ok: bool,
}
