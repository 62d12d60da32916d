//! Tests of the driver against a scripted fake instrument (over `tokio::io::duplex`) and, for
//! the link supervisor, real ptys.

mod codec_tests;
mod command_tests;
pub(crate) mod fake;
mod link_tests;
mod stream_tests;
pub(crate) mod support;
