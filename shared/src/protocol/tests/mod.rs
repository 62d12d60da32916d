//! Tests of the protocol module that need more than one file's worth of set-up.

mod answer_tests;
mod command_tests;
mod frame_tests;
mod lemibin_tests;
mod strategies;
mod stream_tests;
