//! A logged-in HTTP client of the API and a WebSocket client of the live stream.

use std::time::Duration;

use futures::StreamExt;
use serde_json::{Value, json};
use taratura_shared::api::LiveMessage;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

/// A reqwest client with the session cookie of one user.
pub struct ApiClient {
    pub http: reqwest::Client,
    pub base_url: String,
    /// `taratura_session=…`, for the WebSocket.
    pub cookie: String,
}

impl ApiClient {
    pub async fn login(base_url: &str, name: &str, password: &str) -> ApiClient {
        Self::login_trusting(base_url, name, password, None).await
    }

    /// [`Self::login`] to a server whose https certificate is signed by `ca_pem` (or is that
    /// self-signed certificate).
    pub async fn login_trusting(
        base_url: &str,
        name: &str,
        password: &str,
        ca_pem: Option<&[u8]>,
    ) -> ApiClient {
        crate::install_crypto_provider();
        let mut builder = reqwest::Client::builder().cookie_store(true);
        if let Some(pem) = ca_pem {
            builder = builder.add_root_certificate(
                reqwest::Certificate::from_pem(pem).expect("a PEM certificate"),
            );
        }
        let http = builder.build().expect("client");
        let response = http
            .post(format!("{base_url}/api/login"))
            .json(&json!({ "name": name, "password": password }))
            .send()
            .await
            .expect("POST /api/login");
        assert_eq!(response.status(), 200, "login as {name}");
        let cookie = response
            .headers()
            .get("set-cookie")
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.split(';').next())
            .expect("a session cookie")
            .to_string();
        ApiClient {
            http,
            base_url: base_url.to_string(),
            cookie,
        }
    }

    /// Sends `request` and answers its status and body text.
    async fn send(&self, request: reqwest::RequestBuilder, what: &str) -> (u16, String) {
        let response = request
            .send()
            .await
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let status = response.status().as_u16();
        (status, response.text().await.unwrap_or_default())
    }

    fn json(answer: (u16, String)) -> (u16, Value) {
        (
            answer.0,
            serde_json::from_str(&answer.1).unwrap_or(Value::Null),
        )
    }

    fn at(&self, path: &str) -> String {
        format!("{}{path}", self.base_url)
    }

    pub async fn get(&self, path: &str) -> (u16, Value) {
        Self::json(self.get_text(path).await)
    }

    /// GET of a text answer (a converted IAGA-2002 day, a certificate).
    pub async fn get_text(&self, path: &str) -> (u16, String) {
        self.send(self.http.get(self.at(path)), "GET").await
    }

    pub async fn post(&self, path: &str, body: Value) -> (u16, Value) {
        Self::json(
            self.send(self.http.post(self.at(path)).json(&body), "POST")
                .await,
        )
    }

    pub async fn put(&self, path: &str, body: Value) -> (u16, Value) {
        Self::json(
            self.send(self.http.put(self.at(path)).json(&body), "PUT")
                .await,
        )
    }

    /// Sends an instrument command; panics unless it succeeded.
    pub async fn command(&self, body: Value) -> Value {
        let (status, answer) = self.post("/api/instrument/commands", body.clone()).await;
        assert_eq!(status, 200, "command {body} failed: {answer}");
        answer
    }

    pub async fn status(&self) -> Value {
        let (status, body) = self.get("/api/instrument/status").await;
        assert_eq!(status, 200, "status: {body}");
        body
    }

    /// Polls the instrument status until `ready` holds, or panics after `timeout`.
    pub async fn wait_status(
        &self,
        timeout: Duration,
        what: &str,
        ready: impl Fn(&Value) -> bool,
    ) -> Value {
        let start = tokio::time::Instant::now();
        loop {
            let status = self.status().await;
            if ready(&status) {
                return status;
            }
            assert!(
                start.elapsed() < timeout,
                "timed out waiting for {what}; status: {status}"
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// Waits (up to a minute) until the instrument streams, is recorded and its coefficients
    /// are known: what a calibration needs before it can start.
    pub async fn wait_streaming_with_coefficients(&self) -> Value {
        self.wait_status(
            Duration::from_secs(60),
            "streaming with coefficients",
            |s| s["recording"] == true && !s["coefficients"].is_null(),
        )
        .await
    }

    /// Waits until `seconds` of the instrument's own clock have passed: that many more frames
    /// (one a second of instrument time, at any simulator rate) instead of a wall-clock sleep
    /// whose worth depends on the rate and on how busy the machine is. Panics after
    /// `timeout` of wall time.
    pub async fn wait_instrument_seconds(&self, seconds: u64, timeout: Duration) -> Value {
        let frames = |s: &Value| s["counters"]["frames"].as_u64().unwrap_or(0);
        let from = frames(&self.status().await);
        self.wait_status(
            timeout,
            &format!("{seconds} s of instrument time ({from} frames before)"),
            |s| frames(s) >= from + seconds,
        )
        .await
    }

    /// Opens the live stream with this user's cookie.
    pub async fn live(&self) -> LiveClient {
        LiveClient::connect(&self.base_url, Some(&self.cookie), None)
            .await
            .expect("live stream")
    }
}

/// A WebSocket client of `/api/live`.
pub struct LiveClient {
    stream: tokio_tungstenite::WebSocketStream<
        tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>,
    >,
}

impl LiveClient {
    /// Connects, optionally with a cookie and an `Origin`; the error is the refusal.
    pub async fn connect(
        base_url: &str,
        cookie: Option<&str>,
        origin: Option<&str>,
    ) -> Result<LiveClient, tokio_tungstenite::tungstenite::Error> {
        let url = format!("{}/api/live", base_url.replacen("http://", "ws://", 1));
        let mut request = url.into_client_request()?;
        if let Some(cookie) = cookie {
            request
                .headers_mut()
                .insert("cookie", cookie.parse().expect("cookie header"));
        }
        if let Some(origin) = origin {
            request
                .headers_mut()
                .insert("origin", origin.parse().expect("origin header"));
        }
        let (stream, _) = tokio_tungstenite::connect_async(request).await?;
        Ok(LiveClient { stream })
    }

    /// The next message, or `None` when the stream ends or nothing comes within `timeout`.
    pub async fn next(&mut self, timeout: Duration) -> Option<LiveMessage> {
        loop {
            let message = tokio::time::timeout(timeout, self.stream.next())
                .await
                .ok()??
                .ok()?;
            if let Message::Text(text) = message {
                return Some(serde_json::from_str(text.as_str()).expect("a live message"));
            }
        }
    }

    /// The next frame message, skipping the others.
    pub async fn next_frame(
        &mut self,
        timeout: Duration,
    ) -> Option<taratura_shared::api::LiveFrame> {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            match self.next(left).await? {
                LiveMessage::Frame(frame) => return Some(frame),
                _ => continue,
            }
        }
    }
}
