//! The app shell in a real browser: the page renders, its navigation is there, and it shows both
//! the server's check value and the same value computed in the browser by the shared core (WASM).

use std::time::Duration;

use anyhow::{Context, ensure};
use fantoccini::Locator;
use taratura_shared::api::k1_check_value;
use taratura_tests::browser::Browser;
use taratura_tests::server::TaraturaServer;

#[tokio::test]
async fn page_shows_server_and_wasm_values() {
    let server = TaraturaServer::start(&[]).await;
    let browser = Browser::start("browser_shell").await;
    let url = server.url("/");
    browser
        .check(|c| async move {
            c.goto(&url).await.context("opening the page")?;
            let server_k1 = c
                .wait()
                .at_most(Duration::from_secs(20))
                .for_element(Locator::Id("server-k1"))
                .await
                .context("the server's K1 value never appeared")?
                .text()
                .await?;
            let wasm_k1 = c.find(Locator::Id("wasm-k1")).await?.text().await?;
            let expected = format!("{:.12} nT/code", k1_check_value());
            ensure!(
                server_k1 == expected,
                "server value {server_k1:?}, expected {expected:?}"
            );
            ensure!(
                wasm_k1 == expected,
                "WASM value {wasm_k1:?}, expected {expected:?}"
            );
            let agreement = c.find(Locator::Id("math-agreement")).await?.text().await?;
            ensure!(agreement.starts_with("yes"), "agreement says {agreement:?}");

            let title = c.find(Locator::Css("header h1")).await?.text().await?;
            ensure!(title == "Taratura", "title {title:?}");
            let nav = c.find(Locator::Css("nav.pages")).await?.text().await?;
            for page in ["Live", "Calibrate", "Coefficients", "History", "Compare"] {
                ensure!(nav.contains(page), "navigation {nav:?} lacks {page}");
            }
            Ok(())
        })
        .await;
}

/// A client-side route survives a reload: the server answers it with the app, which shows the
/// matching page.
#[tokio::test]
async fn deep_link_renders_its_page() {
    let server = TaraturaServer::start(&[]).await;
    let browser = Browser::start("browser_deep_link").await;
    let url = server.url("/history");
    browser
        .check(|c| async move {
            c.goto(&url).await?;
            let heading = c
                .wait()
                .at_most(Duration::from_secs(20))
                .for_element(Locator::Css("main section.panel h2"))
                .await
                .context("no page rendered")?
                .text()
                .await?;
            ensure!(heading == "Coefficient history", "heading {heading:?}");
            let current = c
                .find(Locator::Css("nav.pages a[aria-current='page']"))
                .await?
                .text()
                .await?;
            ensure!(
                current == "History",
                "current page in navigation {current:?}"
            );
            Ok(())
        })
        .await;
}
