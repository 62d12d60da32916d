//! A simulated LEMI-025 and GSM-90 on pseudo-terminals (`taratura simulate`, `serve
//! --simulate`): a physical model, not a replay.

pub mod field;
pub mod frames;
pub mod model;
pub mod orientation;
pub mod rng;
pub mod settling;
pub mod truth;
