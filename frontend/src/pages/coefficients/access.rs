//! Who may do what on this page: observers see everything read-only; operators may prepare a
//! set (edit, import); only the operator holding control reads from and writes to the
//! instrument. The server enforces the same rules; this only hides what would be refused.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{ControlStatus, Role, UserInfo};

use crate::api::post_json;
use crate::i18n::{t, tf};
use crate::live::LiveFeed;

#[derive(Debug, Clone, PartialEq)]
pub enum Access {
    /// Not logged in, or /api/me not answered yet.
    Nobody,
    Observer,
    Operator {
        holds_control: bool,
    },
}

impl Access {
    pub fn from(me: Option<&UserInfo>, controller: Option<&str>) -> Access {
        match me {
            None => Access::Nobody,
            Some(user) if user.role == Role::Observer => Access::Observer,
            Some(user) => Access::Operator {
                holds_control: controller == Some(user.name.as_str()),
            },
        }
    }

    /// May prepare a set: edit fields, import a file.
    pub fn can_edit(&self) -> bool {
        matches!(self, Access::Operator { .. })
    }

    /// May read from and write to the instrument.
    pub fn can_command(&self) -> bool {
        matches!(
            self,
            Access::Operator {
                holds_control: true
            }
        )
    }
}

/// A line under the title that says what this user may do here, with a button to take
/// control for an operator who does not hold it.
#[component]
pub fn AccessNote(access: Memo<Access>) -> impl IntoView {
    let feed = LiveFeed::use_context();
    let error = RwSignal::new(None::<String>);
    let take = move |_| {
        spawn_local(async move {
            match post_json::<_, ControlStatus>("/api/control/take", &serde_json::json!({})).await {
                Ok(_) => error.set(None),
                Err(message) => error.set(Some(message)),
            }
        });
    };
    let holder = move || {
        feed.status
            .with(|s| s.as_ref().and_then(|s| s.controller.clone()))
    };
    view! {
        <p class="access-note muted" id="access-note">
            {move || match access.get() {
                Access::Nobody => t("coefficients.access.nobody"),
                Access::Observer => t("coefficients.access.observer"),
                Access::Operator { holds_control: true } => t("coefficients.access.controller"),
                Access::Operator { holds_control: false } => match holder() {
                    Some(name) => tf("coefficients.access.held_by", &[("name", name)]),
                    None => t("coefficients.access.no_control"),
                },
            }}
            <Show when=move || access.get() == Access::Operator { holds_control: false }>
                " " <button id="take-control" on:click=take>{move || t("coefficients.access.take")}</button>
            </Show>
            {move || error.get().map(|e| view! { " " <span class="bad">{e}</span> })}
        </p>
    }
}
