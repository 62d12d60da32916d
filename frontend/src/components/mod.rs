//! Components shared by several pages, one concern each.

mod confirm_dialog;
mod control_bar;
mod health_panel;
mod language_switch;
mod status_panel;
mod user_bar;
mod variation_chart;

pub use confirm_dialog::ConfirmDialog;
pub use control_bar::ControlBar;
pub use health_panel::HealthPanel;
pub use language_switch::LanguageSwitch;
pub use status_panel::StatusPanel;
pub use user_bar::UserBar;
pub use variation_chart::VariationChart;
