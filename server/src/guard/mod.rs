//! What stands between a hostile web page and the instrument, besides the session cookie's
//! `SameSite=Strict`: a page on another site that the operator has open must not be able to
//! take control, set a DAC code or write coefficients with the operator's cookie, nor frame,
//! sniff or script this server's pages.
//!
//! - [`origin`]: which origins may act with a browser's cookie (the live WebSocket uses it too).
//! - [`cross_site`]: every state-changing request from a foreign origin is refused.
//! - [`headers`]: the security headers of every answer, and the pages' Content-Security-Policy
//!   (the inline scripts and styles a page really has, allowed by their hashes).
//! - [`BODY_LIMIT`]: the largest request body a route takes unless it names its own.
//!
//! Not here: authentication and roles (`auth`), the WebSocket's own origin check (`live`).

pub mod cross_site;
pub mod headers;
pub mod origin;

#[cfg(test)]
mod tests;

pub use cross_site::refuse_cross_site_writes;
pub use headers::{document_policy, security_headers};
pub use origin::origin_allowed;

/// The request body limit of every route that does not set its own: the JSON bodies of logins,
/// commands, coefficient sets and actions are a few kilobytes. The routes that take files name
/// theirs (`reference/iaga`, a calibration's `actions` with a comparison's days, the archive's
/// items).
pub const BODY_LIMIT: usize = 256 * 1024;
