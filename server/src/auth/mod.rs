//! Who is asking: password hashing, login-session tokens and cookies, the `CurrentUser` /
//! `Operator` extractors, the instrument control holder, the first operator, and the slowing
//! down of password guessing.

use chrono::TimeDelta;

pub mod control;
pub mod control_watch;
pub mod cookie;
pub mod extract;
pub mod first_start;
pub mod password;
pub mod throttle;
pub mod token;

pub use control::{ControlError, ControlLock, Taken, require_control};
pub use control_watch::spawn_control_watch;
pub use cookie::SESSION_COOKIE;
pub use extract::{CurrentUser, Operator};
pub use first_start::{ensure_first_operator, first_operator_notice};
pub use throttle::LoginThrottle;

/// How long a login lasts: long enough for a calibration spread over several days.
pub const SESSION_LIFETIME: TimeDelta = TimeDelta::days(7);
