//! The Taratura server: HTTP API, bundled front end and the `taratura` command line.

pub mod api;
pub mod app;
pub mod archive;
pub mod auth;
pub mod bridge;
pub mod calibration;
pub mod cli;
pub mod commands;
pub mod error;
pub mod guard;
pub mod history;
pub mod instrument;
pub mod live;
pub mod recording;
pub mod reference;
pub mod serve;
pub mod simulator;
pub mod state;
pub mod storage;
pub mod tls;
pub mod ui;

pub use app::app;
pub use state::AppState;
