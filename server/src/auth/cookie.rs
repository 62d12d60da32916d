//! The `taratura_session` cookie that carries the login token.

use axum::http::{HeaderMap, HeaderValue, header};
use chrono::TimeDelta;

/// Name of the session cookie.
pub const SESSION_COOKIE: &str = "taratura_session";

/// `Set-Cookie` value that stores `token` in the browser for `lifetime`. HttpOnly (page
/// scripts cannot read it), SameSite=Strict (other sites cannot send commands with it), and
/// `Secure` when the server speaks TLS (`https`): the browser then never sends it in clear.
/// Plain HTTP, the usual observatory LAN, cannot have `Secure` (the browser would drop the
/// cookie).
pub fn set_session_cookie(token: &str, lifetime: TimeDelta, https: bool) -> Option<HeaderValue> {
    let max_age = lifetime.num_seconds().max(0);
    let secure = if https { "; Secure" } else { "" };
    HeaderValue::from_str(&format!(
        "{SESSION_COOKIE}={token}; HttpOnly; SameSite=Strict; Path=/; Max-Age={max_age}{secure}"
    ))
    .ok()
}

/// `Set-Cookie` value that makes the browser forget the session.
pub fn clear_session_cookie() -> HeaderValue {
    HeaderValue::from_static("taratura_session=; HttpOnly; SameSite=Strict; Path=/; Max-Age=0")
}

/// The session token sent in the request's `Cookie` header(s), if any.
pub fn session_token(headers: &HeaderMap) -> Option<&str> {
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(';'))
        .filter_map(|pair| pair.trim().split_once('='))
        .find(|(name, _)| *name == SESSION_COOKIE)
        .map(|(_, token)| token.trim_matches('"'))
        .filter(|token| !token.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(cookies: &[&str]) -> HeaderMap {
        let mut map = HeaderMap::new();
        for cookie in cookies {
            map.append(
                header::COOKIE,
                HeaderValue::from_str(cookie).expect("value"),
            );
        }
        map
    }

    #[test]
    fn the_set_cookie_has_the_protective_attributes() {
        let value = set_session_cookie("abc123", TimeDelta::days(7), false).expect("value");
        assert_eq!(
            value.to_str().expect("ascii"),
            "taratura_session=abc123; HttpOnly; SameSite=Strict; Path=/; Max-Age=604800"
        );
        let value = set_session_cookie("abc123", TimeDelta::days(7), true).expect("value");
        assert_eq!(
            value.to_str().expect("ascii"),
            "taratura_session=abc123; HttpOnly; SameSite=Strict; Path=/; Max-Age=604800; Secure"
        );
        assert!(set_session_cookie("bad\ntoken", TimeDelta::days(1), false).is_none());
        assert!(
            clear_session_cookie()
                .to_str()
                .expect("ascii")
                .contains("Max-Age=0")
        );
    }

    #[test]
    fn the_token_is_found_among_other_cookies_and_headers() {
        assert_eq!(
            session_token(&headers(&["theme=dark; taratura_session=tok1; lang=it"])),
            Some("tok1")
        );
        assert_eq!(
            session_token(&headers(&["theme=dark", "taratura_session=tok2"])),
            Some("tok2")
        );
        assert_eq!(
            session_token(&headers(&["taratura_session=\"tok3\""])),
            Some("tok3")
        );
    }

    #[test]
    fn no_or_empty_or_lookalike_cookie_is_no_token() {
        assert_eq!(session_token(&headers(&[])), None);
        assert_eq!(session_token(&headers(&["taratura_session="])), None);
        assert_eq!(session_token(&headers(&["x_taratura_session=tok"])), None);
        assert_eq!(session_token(&headers(&["taratura_sessionx=tok"])), None);
    }
}
