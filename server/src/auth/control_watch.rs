//! Control must not outlive its holder's ability to use it: when the holder has no live
//! operator session any more (the login expired, the user was removed or made an observer),
//! control is released, so the next operator need not force it away.

use std::sync::Arc;
use std::time::Duration;

use tokio::task::JoinHandle;

use crate::AppState;
use crate::storage::StorageError;

/// How often the holder is checked.
pub const CONTROL_WATCH_EVERY: Duration = Duration::from_secs(60);

/// Releases control if its holder has no live operator session; returns whom it was released
/// from.
pub async fn release_orphaned_control(state: &AppState) -> Result<Option<String>, StorageError> {
    let Some(holder) = state.control.holder() else {
        return Ok(None);
    };
    if state.storage.operator_has_session(&holder).await? {
        return Ok(None);
    }
    if state.control.release_if_held_by(&holder) {
        state.publish_controller();
        tracing::info!(user = %holder, "instrument control released: its holder has no live operator session");
        return Ok(Some(holder));
    }
    Ok(None)
}

/// Checks every [`CONTROL_WATCH_EVERY`] for as long as the server runs.
pub fn spawn_control_watch(state: Arc<AppState>) -> JoinHandle<()> {
    tokio::spawn(async move {
        let mut every = tokio::time::interval(CONTROL_WATCH_EVERY);
        loop {
            every.tick().await;
            if let Err(error) = release_orphaned_control(&state).await {
                tracing::warn!(%error, "cannot check the instrument control holder");
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::test_support::{login, state_with_users};

    #[tokio::test]
    async fn control_goes_when_its_holders_session_has_ended() {
        let state = state_with_users().await;
        let cookie = login(&state, "anna", "anna-password").await;
        state.control.take("anna", false).expect("free");
        assert_eq!(release_orphaned_control(&state).await.expect("check"), None);
        assert_eq!(state.control.holder().as_deref(), Some("anna"));

        // Her session ends (as on expiry): control is freed.
        let token = cookie.split_once('=').map(|(_, t)| t).expect("token");
        assert!(state.storage.delete_session(token).await.expect("delete"));
        assert_eq!(
            release_orphaned_control(&state).await.expect("check"),
            Some("anna".to_string())
        );
        assert_eq!(state.control.holder(), None);
        assert_eq!(release_orphaned_control(&state).await.expect("check"), None);
    }
}
