//! Who this browser is logged in as (`GET /api/me`), fetched once and shared: every page
//! decides from it whether to show command buttons at all. Observers get none — the server
//! refuses their commands anyway, but a button that can only fail is noise on a tablet.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{Role, UserInfo};

use crate::api::get_json;

/// The logged-in user, `None` until known or when nobody is logged in.
#[derive(Debug, Clone, Copy)]
pub struct Me(pub RwSignal<Option<UserInfo>>);

impl Me {
    /// Puts the user in context and fetches it.
    pub fn provide() {
        let me = Me(RwSignal::new(None));
        provide_context(me);
        spawn_local(async move {
            if let Ok(user) = get_json::<UserInfo>("/api/me").await {
                me.0.set(Some(user));
            }
        });
    }

    pub fn use_context() -> Me {
        use_context::<Me>().unwrap_or(Me(RwSignal::new(None)))
    }

    /// Whether the user may command the instrument (reactive).
    pub fn is_operator(self) -> bool {
        self.0
            .with(|u| u.as_ref().is_some_and(|u| u.role == Role::Operator))
    }

    /// The user's name, if logged in (reactive).
    pub fn name(self) -> Option<String> {
        self.0.with(|u| u.as_ref().map(|u| u.name.clone()))
    }
}
