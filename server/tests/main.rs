//! The server crate's black-box tests (the `taratura` binary, the simulator on ptys) in one
//! test binary: one link instead of one per file; cargo-nextest runs each test in a process of
//! its own.

mod cli_json;
mod support;

mod cli_card_text;
mod cli_convert;
mod cli_decode;
mod cli_def;
mod cli_iaga;
mod cli_imagcdf;
mod cli_k1;
mod cli_k2;
mod cli_simulate;
mod cli_user;
mod cli_vector;
mod recording_lemibin;
mod serve_data_dir;
mod simulator_calibration;
mod simulator_control;
mod simulator_device;
mod simulator_persist;
mod simulator_pty;
