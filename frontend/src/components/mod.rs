//! Components shared by several pages, one concern each.

mod health_panel;

pub use health_panel::HealthPanel;
