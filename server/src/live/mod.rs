//! The live stream: every decoded frame, reference reading and status change, serialised once
//! and broadcast to every connected browser over WebSocket.
//!
//! Each client has its own place in a bounded broadcast ring. A client too slow to keep up
//! loses its own oldest messages and is told how many (`{"type":"lagged"}`); the serial task
//! and the other clients never wait for it.

mod hub;
mod ws;

pub use crate::guard::origin_allowed;
pub use hub::LiveHub;
pub use ws::{forward, router};
