//! Debian Chromium driven through chromedriver, for tests that look at the page as a person would.

use std::future::Future;
use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;

use fantoccini::wd::WebDriverCompatibleCommand;
use fantoccini::{Client, ClientBuilder};
use serde_json::json;
use tokio::process::{Child, Command};

use crate::{artifacts_dir, free_port};

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// A headless Chromium session; the browser and its driver end when this is dropped.
pub struct Browser {
    pub client: Client,
    driver: Child,
    name: String,
    profile: PathBuf,
}

impl Browser {
    /// Starts chromedriver on a free port and opens a fresh headless Chromium.
    /// `name` names the folder under `target/test-artifacts/` used on failure.
    pub async fn start(name: &str) -> Browser {
        crate::install_crypto_provider();
        for tool in [CHROMIUM, CHROMEDRIVER] {
            assert!(
                std::path::Path::new(tool).exists(),
                "{tool} is missing: run scripts/setup (it installs Debian's chromium and chromium-driver)"
            );
        }
        let port = free_port();
        let artifacts = artifacts_dir(name);
        let driver = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .arg(format!(
                "--log-path={}",
                artifacts.join("chromedriver.log").display()
            ))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .kill_on_drop(true)
            .spawn()
            .expect("cannot start chromedriver");
        let profile =
            std::env::temp_dir().join(format!("taratura-chromium-{}-{port}", std::process::id()));
        let mut caps = serde_json::Map::new();
        caps.insert(
            "goog:chromeOptions".into(),
            json!({
                "binary": CHROMIUM,
                // As root Chromium needs --no-sandbox; the background-networking flags keep it
                // from flooding the closed network with connection attempts.
                "args": [
                    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                    "--no-first-run", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync",
                    "--disable-dev-shm-usage", "--window-size=1280,900",
                    format!("--user-data-dir={}", profile.display()),
                ],
            }),
        );
        caps.insert("goog:loggingPrefs".into(), json!({ "browser": "ALL" }));
        let url = format!("http://127.0.0.1:{port}");
        let mut last_error = String::new();
        for _ in 0..100 {
            match ClientBuilder::rustls()
                .expect("rustls client")
                .capabilities(caps.clone())
                .connect(&url)
                .await
            {
                Ok(client) => {
                    return Browser {
                        client,
                        driver,
                        name: name.to_string(),
                        profile,
                    };
                }
                Err(e) => {
                    last_error = e.to_string();
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
            }
        }
        panic!("cannot open a Chromium session through chromedriver: {last_error}");
    }

    /// Runs the test body; if it fails, saves a screenshot, the page source and the browser
    /// console log under `target/test-artifacts/<name>/` and then fails the test.
    pub async fn check<F, Fut>(self, body: F)
    where
        F: FnOnce(Client) -> Fut,
        Fut: Future<Output = anyhow::Result<()>>,
    {
        let mut outcome = body(self.client.clone()).await;
        // Every page the test saw ran under the server's Content-Security-Policy: anything it
        // refused (an inline style the page sets, a script) is a failure, even where the page
        // looked right.
        if outcome.is_ok()
            && let Ok(console) = self.console_log().await
        {
            let refused: Vec<&str> = console
                .lines()
                .filter(|line| line.contains("Content Security Policy"))
                .collect();
            if !refused.is_empty() {
                outcome = Err(anyhow::anyhow!(
                    "the page broke its Content-Security-Policy:\n{}",
                    refused.join("\n")
                ));
            }
        }
        // TARATURA_SCREENSHOTS=1 keeps a picture of passing tests too, to look at the pages.
        if outcome.is_ok()
            && std::env::var_os("TARATURA_SCREENSHOTS").is_some()
            && let Ok(png) = self.client.screenshot().await
        {
            let _ = std::fs::write(artifacts_dir(&self.name).join("passed.png"), png);
        }
        if let Err(err) = outcome {
            let dir = artifacts_dir(&self.name);
            if let Ok(png) = self.client.screenshot().await {
                let _ = std::fs::write(dir.join("screenshot.png"), png);
            }
            if let Ok(source) = self.client.source().await {
                let _ = std::fs::write(dir.join("page.html"), source);
            }
            let console = self
                .console_log()
                .await
                .unwrap_or_else(|e| format!("(no console log: {e})"));
            let _ = std::fs::write(dir.join("console.log"), &console);
            self.close().await;
            panic!(
                "{err:#}\nbrowser console:\n{console}\nartifacts saved in {}",
                dir.display()
            );
        }
        self.close().await;
    }

    /// The browser console so far (chromedriver's legacy log endpoint).
    pub async fn console_log(&self) -> anyhow::Result<String> {
        let value = self.client.issue_cmd(BrowserLog).await?;
        let entries = value.as_array().cloned().unwrap_or_default();
        Ok(entries
            .iter()
            .map(|e| {
                format!(
                    "{} {}",
                    e["level"].as_str().unwrap_or("?"),
                    e["message"].as_str().unwrap_or("")
                )
            })
            .collect::<Vec<_>>()
            .join("\n"))
    }

    /// Ends the browser session and its driver (a test with a second browser closes it so).
    pub async fn close(mut self) {
        let _ = self.client.clone().close().await;
        let _ = self.driver.kill().await;
        let _ = std::fs::remove_dir_all(&self.profile);
    }
}

/// `POST /session/{id}/se/log {"type": "browser"}`: chromedriver's console log.
#[derive(Debug)]
struct BrowserLog;

impl WebDriverCompatibleCommand for BrowserLog {
    fn endpoint(
        &self,
        base_url: &url::Url,
        session_id: Option<&str>,
    ) -> Result<url::Url, url::ParseError> {
        base_url.join(&format!(
            "session/{}/se/log",
            session_id.unwrap_or_default()
        ))
    }

    fn method_and_body(&self, _request_url: &url::Url) -> (http::Method, Option<String>) {
        (
            http::Method::POST,
            Some(json!({ "type": "browser" }).to_string()),
        )
    }
}
