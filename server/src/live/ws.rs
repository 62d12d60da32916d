//! `GET /api/live`: the WebSocket end of the live stream.

use std::sync::Arc;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::{CloseFrame, Message, WebSocketUpgrade, close_code};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use futures::{Sink, SinkExt, Stream, StreamExt};
use taratura_shared::api::LiveMessage;
use tokio::sync::broadcast::{self, error::RecvError};
use tokio::time::{Duration, Instant};

use super::origin_allowed;
use crate::AppState;
use crate::auth::CurrentUser;
use crate::auth::cookie::session_token;
use crate::error::ApiError;

pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/live", get(upgrade))
}

/// Any logged-in user (observers too) may watch; a foreign `Origin` is refused before the
/// cookie is even looked at.
async fn upgrade(
    State(state): State<Arc<AppState>>,
    user: Result<CurrentUser, ApiError>,
    headers: HeaderMap,
    ws: WebSocketUpgrade,
) -> Response {
    if !origin_allowed(&headers, &state.allowed_origins) {
        tracing::warn!(origin = ?headers.get("origin"), "refused a WebSocket from a foreign origin");
        return ApiError::Forbidden("WebSocket from a foreign origin refused".into())
            .into_response();
    }
    let user = match user {
        Ok(CurrentUser(user)) => user,
        Err(refused) => return refused.into_response(),
    };
    tracing::debug!(user = %user.name, clients = state.live.clients() + 1, "live client connected");
    let rx = state.live.subscribe();
    let hello = state.live_hello();
    let token = session_token(&headers).unwrap_or_default().to_string();
    let ended = session_ended(state.clone(), token);
    ws.on_upgrade(move |socket| async move {
        let (sink, stream) = socket.split();
        if let Err(err) = forward(hello, rx, sink, stream, ended).await {
            tracing::debug!(error = %err, "live client went away");
        }
    })
    .into_response()
}

/// How often an open live stream checks that its login session still exists (a logout, an
/// expiry, a changed password end it), and pings the client (a dead connection then fails
/// and is dropped).
pub const SESSION_RECHECK: Duration = Duration::from_secs(30);

/// Resolves when the login session behind `token` has ended.
async fn session_ended(state: Arc<AppState>, token: String) {
    let mut every = tokio::time::interval_at(Instant::now() + SESSION_RECHECK, SESSION_RECHECK);
    loop {
        every.tick().await;
        match state.storage.user_for_session(&token).await {
            Ok(Some(_)) => {}
            Ok(None) => return,
            // The database hiccuped: keep streaming, ask again next time.
            Err(error) => tracing::warn!(%error, "cannot check a live client's session"),
        }
    }
}

/// Pumps the live stream to one client until it closes, the hub goes away, or `ended`
/// resolves (the login session is over: the client is told so in the close frame).
///
/// Written against `Sink`/`Stream` so that tests drive it with channels. `hello` messages are
/// sent first (the current status, so a new page shows the state at once). The client is
/// pinged every [`SESSION_RECHECK`].
pub async fn forward<S, R, E>(
    hello: Vec<Arc<str>>,
    mut rx: broadcast::Receiver<Arc<str>>,
    mut sink: S,
    mut incoming: R,
    ended: impl Future<Output = ()>,
) -> Result<(), S::Error>
where
    S: Sink<Message> + Unpin,
    R: Stream<Item = Result<Message, E>> + Unpin,
{
    for text in hello {
        sink.send(Message::Text(text.as_ref().into())).await?;
    }
    let mut ended = std::pin::pin!(ended);
    let mut ping = tokio::time::interval_at(Instant::now() + SESSION_RECHECK, SESSION_RECHECK);
    loop {
        tokio::select! {
            () = &mut ended => {
                let close = CloseFrame {
                    code: close_code::POLICY,
                    reason: "the login session has ended: log in again".into(),
                };
                let _ = sink.send(Message::Close(Some(close))).await;
                return Ok(());
            }
            _ = ping.tick() => sink.send(Message::Ping(Default::default())).await?,
            message = rx.recv() => match message {
                Ok(text) => sink.send(Message::Text(text.as_ref().into())).await?,
                Err(RecvError::Lagged(missed)) => {
                    let notice = LiveMessage::Lagged { missed };
                    let json = serde_json::to_string(&notice).unwrap_or_default();
                    sink.send(Message::Text(json.into())).await?;
                }
                Err(RecvError::Closed) => break,
            },
            frame = incoming.next() => match frame {
                // The stream is one-way; a client message is only ever a ping or a close.
                Some(Ok(Message::Close(_))) | Some(Err(_)) | None => break,
                Some(Ok(_)) => {}
            },
        }
    }
    let _ = sink.send(Message::Close(None)).await;
    Ok(())
}

#[cfg(test)]
mod tests {
    use futures::channel::mpsc;

    use super::*;
    use crate::live::LiveHub;

    fn text(m: &Message) -> String {
        match m {
            Message::Text(t) => t.to_string(),
            other => panic!("not text: {other:?}"),
        }
    }

    #[tokio::test]
    async fn every_message_reaches_the_client_in_order_after_the_hello() {
        let hub = LiveHub::new(16);
        let rx = hub.subscribe();
        let (sink, mut out) = mpsc::unbounded::<Message>();
        let (_client_tx, incoming) = mpsc::unbounded::<Result<Message, std::io::Error>>();
        let task = tokio::spawn(forward(
            vec![Arc::from("{\"hello\":1}")],
            rx,
            sink,
            incoming,
            std::future::pending(),
        ));
        for missed in 1..=3 {
            hub.publish(&LiveMessage::Lagged { missed });
        }
        assert_eq!(text(&out.next().await.expect("hello")), "{\"hello\":1}");
        for missed in 1..=3 {
            let got: LiveMessage =
                serde_json::from_str(&text(&out.next().await.expect("message"))).expect("json");
            assert_eq!(got, LiveMessage::Lagged { missed });
        }
        drop(hub);
        assert!(matches!(out.next().await, Some(Message::Close(_))));
        task.await.expect("task").expect("no sink error");
    }

    #[tokio::test]
    async fn a_slow_client_loses_its_oldest_messages_and_is_told_how_many() {
        let hub = LiveHub::new(4);
        let rx = hub.subscribe();
        // The client is not reading yet: publish 10 messages into a ring of 4.
        for missed in 100..110 {
            hub.publish(&LiveMessage::Lagged { missed });
        }
        let (sink, mut out) = mpsc::unbounded::<Message>();
        let (_client_tx, incoming) = mpsc::unbounded::<Result<Message, std::io::Error>>();
        let _task = tokio::spawn(forward(
            Vec::new(),
            rx,
            sink,
            incoming,
            std::future::pending(),
        ));
        let first: LiveMessage =
            serde_json::from_str(&text(&out.next().await.expect("notice"))).expect("json");
        assert_eq!(first, LiveMessage::Lagged { missed: 6 });
        // Then the 4 newest, in order.
        for missed in 106..110 {
            let got: LiveMessage =
                serde_json::from_str(&text(&out.next().await.expect("message"))).expect("json");
            assert_eq!(got, LiveMessage::Lagged { missed });
        }
    }

    #[tokio::test]
    async fn a_stalled_client_does_not_hold_up_the_others() {
        let hub = LiveHub::new(8);
        // Stalled: a bounded sink nobody reads.
        let (stalled_sink, _stalled_out) = mpsc::channel::<Message>(0);
        let (_a, stalled_in) = mpsc::unbounded::<Result<Message, std::io::Error>>();
        let _stalled = tokio::spawn(forward(
            Vec::new(),
            hub.subscribe(),
            stalled_sink,
            stalled_in,
            std::future::pending(),
        ));
        let (sink, mut out) = mpsc::unbounded::<Message>();
        let (_b, incoming) = mpsc::unbounded::<Result<Message, std::io::Error>>();
        let _ok = tokio::spawn(forward(
            Vec::new(),
            hub.subscribe(),
            sink,
            incoming,
            std::future::pending(),
        ));
        for missed in 0..100 {
            assert_eq!(
                hub.publish(&LiveMessage::Lagged { missed }),
                2,
                "publish never blocks"
            );
            let got: LiveMessage =
                serde_json::from_str(&text(&out.next().await.expect("message"))).expect("json");
            assert_eq!(got, LiveMessage::Lagged { missed });
        }
    }

    #[tokio::test]
    async fn the_client_closing_ends_the_pump() {
        let hub = LiveHub::new(4);
        let (sink, _out) = mpsc::unbounded::<Message>();
        let (client_tx, incoming) = mpsc::unbounded::<Result<Message, std::io::Error>>();
        let task = tokio::spawn(forward(
            Vec::new(),
            hub.subscribe(),
            sink,
            incoming,
            std::future::pending(),
        ));
        client_tx
            .unbounded_send(Ok(Message::Close(None)))
            .expect("send close");
        task.await.expect("task").expect("ok");
        assert_eq!(hub.clients(), 0, "the client's place in the ring is gone");
    }

    #[tokio::test]
    async fn an_ended_session_closes_the_stream_with_its_reason() {
        let hub = LiveHub::new(4);
        let (sink, mut out) = mpsc::unbounded::<Message>();
        let (_client_tx, incoming) = mpsc::unbounded::<Result<Message, std::io::Error>>();
        let (end, ended) = tokio::sync::oneshot::channel::<()>();
        let task = tokio::spawn(forward(
            Vec::new(),
            hub.subscribe(),
            sink,
            incoming,
            async move {
                let _ = ended.await;
            },
        ));
        hub.publish(&LiveMessage::Lagged { missed: 1 });
        assert!(matches!(out.next().await, Some(Message::Text(_))));
        end.send(()).expect("the pump is running");
        match out.next().await {
            Some(Message::Close(Some(frame))) => {
                assert_eq!(frame.code, close_code::POLICY);
                assert_eq!(
                    frame.reason.as_str(),
                    "the login session has ended: log in again"
                );
            }
            other => panic!("expected a close frame, got {other:?}"),
        }
        task.await.expect("task").expect("ok");
    }

    #[tokio::test(start_paused = true)]
    async fn the_client_is_pinged_while_nothing_happens() {
        let hub = LiveHub::new(4);
        let (sink, mut out) = mpsc::unbounded::<Message>();
        let (_client_tx, incoming) = mpsc::unbounded::<Result<Message, std::io::Error>>();
        let _task = tokio::spawn(forward(
            Vec::new(),
            hub.subscribe(),
            sink,
            incoming,
            std::future::pending(),
        ));
        assert!(matches!(out.next().await, Some(Message::Ping(_))));
        assert!(hub.clients() == 1);
    }
}
