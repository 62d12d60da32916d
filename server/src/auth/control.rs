//! The instrument control holder: one operator at a time sends commands, so two people cannot
//! null the same axis at once. In memory only: after a restart nobody holds control.

use std::sync::{Mutex, MutexGuard, PoisonError};

use super::extract::Operator;
use crate::AppState;
use crate::error::ApiError;

/// Who holds control of the instrument, if anyone.
#[derive(Debug, Default)]
pub struct ControlLock {
    holder: Mutex<Option<String>>,
}

/// What [`ControlLock::take`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Taken {
    /// Control was free and is now the caller's.
    Free,
    /// The caller already held it.
    AlreadyHeld,
    /// Forced away from `from`.
    From { from: String },
}

/// Why control could not be taken or released.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ControlError {
    #[error(
        "instrument control is held by '{0}': ask them to release it, or take it over with force"
    )]
    HeldBy(String),
    #[error("you do not hold instrument control (nobody does)")]
    NotHeld,
    #[error("you do not hold instrument control ('{0}' does)")]
    NotHolder(String),
}

impl ControlLock {
    /// The holder's user name.
    pub fn holder(&self) -> Option<String> {
        self.lock().clone()
    }

    /// Gives control to `user` if it is free or already theirs; with `force`, also when someone
    /// else holds it.
    pub fn take(&self, user: &str, force: bool) -> Result<Taken, ControlError> {
        let mut holder = self.lock();
        let taken = match holder.as_deref() {
            None => Taken::Free,
            Some(current) if current == user => Taken::AlreadyHeld,
            Some(current) if force => Taken::From {
                from: current.to_string(),
            },
            Some(current) => return Err(ControlError::HeldBy(current.to_string())),
        };
        *holder = Some(user.to_string());
        Ok(taken)
    }

    /// Frees control; only its holder may.
    pub fn release(&self, user: &str) -> Result<(), ControlError> {
        let mut holder = self.lock();
        match holder.as_deref() {
            Some(current) if current == user => {
                *holder = None;
                Ok(())
            }
            Some(current) => Err(ControlError::NotHolder(current.to_string())),
            None => Err(ControlError::NotHeld),
        }
    }

    /// Frees control if `user` holds it (logging out); true if it did.
    pub fn release_if_held_by(&self, user: &str) -> bool {
        let mut holder = self.lock();
        if holder.as_deref() == Some(user) {
            *holder = None;
            true
        } else {
            false
        }
    }

    fn lock(&self) -> MutexGuard<'_, Option<String>> {
        // The guarded value is a plain Option, consistent even if a holder panicked.
        self.holder.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// For handlers of commands that change the instrument: `operator` must hold control.
/// 409 when someone else holds it or nobody does (the message says what to do).
pub fn require_control(state: &AppState, operator: &Operator) -> Result<(), ApiError> {
    match state.control.holder() {
        Some(holder) if holder == operator.name() => Ok(()),
        Some(holder) => Err(ApiError::Conflict(ControlError::HeldBy(holder).to_string())),
        None => Err(ApiError::Conflict(
            "take instrument control first (POST /api/control/take)".into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_is_taken_when_free_and_kept_by_its_holder() {
        let lock = ControlLock::default();
        assert_eq!(lock.holder(), None);
        assert_eq!(lock.take("anna", false), Ok(Taken::Free));
        assert_eq!(lock.take("anna", false), Ok(Taken::AlreadyHeld));
        assert_eq!(lock.holder().as_deref(), Some("anna"));
    }

    #[test]
    fn someone_else_needs_force() {
        let lock = ControlLock::default();
        lock.take("anna", false).expect("free");
        let err = lock.take("bruno", false).expect_err("held");
        assert_eq!(err, ControlError::HeldBy("anna".into()));
        assert!(err.to_string().contains("held by 'anna'"), "{err}");
        assert_eq!(lock.holder().as_deref(), Some("anna"));
        assert_eq!(
            lock.take("bruno", true),
            Ok(Taken::From {
                from: "anna".into()
            })
        );
        assert_eq!(lock.holder().as_deref(), Some("bruno"));
    }

    #[test]
    fn only_the_holder_releases() {
        let lock = ControlLock::default();
        assert_eq!(lock.release("anna"), Err(ControlError::NotHeld));
        lock.take("anna", false).expect("free");
        assert_eq!(
            lock.release("bruno"),
            Err(ControlError::NotHolder("anna".into()))
        );
        assert!(!lock.release_if_held_by("bruno"));
        assert_eq!(lock.holder().as_deref(), Some("anna"));
        assert_eq!(lock.release("anna"), Ok(()));
        assert_eq!(lock.holder(), None);
        lock.take("anna", false).expect("free");
        assert!(lock.release_if_held_by("anna"));
        assert_eq!(lock.holder(), None);
    }
}
