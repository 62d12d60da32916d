//! Who is logged in, with a login form when nobody is. Observers and operators both log in;
//! only operators may change the instrument.

use leptos::prelude::*;
use leptos::task::spawn_local;
use taratura_shared::api::{LoginRequest, UserInfo};

use crate::api::{Fetched, post_json};
use crate::i18n::t;

/// Shown in the top bar. No props.
#[component]
pub fn UserBar() -> impl IntoView {
    let me = Fetched::<UserInfo>::new(|| "/api/me".into());
    let name = RwSignal::new(String::new());
    let password = RwSignal::new(String::new());
    let error = RwSignal::new(None::<String>);

    let login = move |ev: leptos::ev::SubmitEvent| {
        ev.prevent_default();
        let request = LoginRequest {
            name: name.get_untracked(),
            password: password.get_untracked(),
        };
        spawn_local(async move {
            match post_json::<_, UserInfo>("/api/login", &request).await {
                // The live stream and every page start again with the new session.
                Ok(_) => reload(),
                Err(message) => error.set(Some(message)),
            }
        });
    };
    let logout = move |_| {
        spawn_local(async move {
            let _ = post_json::<_, serde_json::Value>("/api/logout", &serde_json::json!({})).await;
            reload();
        });
    };

    view! {
        <div class="user-bar">
            <Suspense fallback=|| ()>
                {move || Suspend::new(async move {
                    match me.answer().await {
                        Ok(user) => view! {
                            <span id="current-user">{user.name.clone()} " · " {move || t(&format!("common.role.{}", user.role.as_str()))}</span>
                            <button on:click=logout>{move || t("common.logout")}</button>
                        }
                        .into_any(),
                        Err(_) => view! {
                            <form id="login" on:submit=login>
                                <input name="name" placeholder=move || t("common.user") autocomplete="username"
                                    bind:value=name />
                                <input name="password" type="password" placeholder=move || t("common.password")
                                    autocomplete="current-password" bind:value=password />
                                <button type="submit">{move || t("common.login")}</button>
                                {move || error.get().map(|e| view! { <span class="bad" id="login-error">{e}</span> })}
                            </form>
                        }
                        .into_any(),
                    }
                })}
            </Suspense>
        </div>
    }
}

fn reload() {
    let _ = window().location().reload();
}
