//! The Taratura server: HTTP API, bundled front end and the `taratura` command line.

pub mod api;
pub mod app;
pub mod cli;
pub mod error;
pub mod serve;
pub mod simulator;
pub mod state;
pub mod ui;

pub use app::app;
pub use state::AppState;
