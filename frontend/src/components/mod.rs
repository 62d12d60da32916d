//! Components shared by several pages, one concern each.

mod confirm_dialog;
mod control_bar;
mod health_panel;
mod language_switch;
mod link_banner;
mod user_bar;

pub use confirm_dialog::ConfirmDialog;
pub use control_bar::ControlBar;
pub use health_panel::HealthPanel;
pub use language_switch::LanguageSwitch;
pub use link_banner::LinkBanner;
pub use user_bar::UserBar;
