//! The History page's two panels about this server, in a real browser: an observatory server
//! started without `--observatory`, pushing to an archive that is down. The operator sees that
//! the observatory is not set, sets it in the page (a refused value shows the server's words),
//! and sees the outbox waiting with the error; once the archive is back, the panel says that
//! everything arrived. An observer sees both panels and no form.
//! Screenshots are saved under `target/test-artifacts/browser_archive/`.

use std::time::Duration;

use anyhow::{Context, ensure};
use fantoccini::{Client, Locator};
use taratura_tests::archive::{TokenStore, token_file};
use taratura_tests::browser::Browser;
use taratura_tests::pages::{
    LAPTOP, TABLET, check_layout, full_page_screenshot, log_in, set_viewport,
};
use taratura_tests::server::TaraturaServer;

const TEST: &str = "browser_archive";

/// Waits until the text of `css` satisfies `done`, and answers it.
async fn text_until(
    c: &Client,
    css: &str,
    seconds: u64,
    done: impl Fn(&str) -> bool,
) -> anyhow::Result<String> {
    let deadline = std::time::Instant::now() + Duration::from_secs(seconds);
    let mut last = String::new();
    while std::time::Instant::now() < deadline {
        if let Ok(element) = c.find(Locator::Css(css)).await {
            last = element.text().await.unwrap_or_default();
            if done(&last) {
                return Ok(last);
            }
        }
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
    anyhow::bail!("{css} never as expected; last {last:?}")
}

async fn type_into(c: &Client, id: &str, text: &str) -> anyhow::Result<()> {
    let input = c
        .find(Locator::Id(id))
        .await
        .with_context(|| format!("#{id}"))?;
    input.clear().await?;
    input.send_keys(text).await?;
    Ok(())
}

#[tokio::test]
async fn the_operator_sets_the_observatory_and_watches_the_outbox_drain() {
    let port = taratura_tests::free_port();
    let listen = format!("127.0.0.1:{port}");
    let mut archive = TaraturaServer::start(&["--archive", "--listen", &listen]).await;
    let secrets = tempfile::tempdir().expect("temp dir");
    let token = token_file(
        TokenStore::DataDir(archive.data_dir()),
        "LAQ",
        secrets.path(),
    );
    // The archive goes down before the observatory ever reaches it.
    assert!(archive.terminate().await.success());

    let url = format!("http://{listen}");
    let server = TaraturaServer::simulated(
        40.0,
        &[
            "--archive-url",
            &url,
            "--archive-token-file",
            token.to_str().expect("UTF-8"),
        ],
    )
    .await;
    server.add_user("watcher", "observer", "watcher-password-1");

    let browser = Browser::start(TEST).await;
    let mut archive = Some(archive);
    browser
        .check(|c| async move {
            set_viewport(&c, LAPTOP).await?;
            log_in(&c, &server.url("/history"), "admin", &server.admin_password).await?;
            let line = text_until(&c, "#own-observatory-line", 20, |t| !t.is_empty()).await?;
            ensure!(line.starts_with("Not set"), "{line:?}");
            // The set read on connecting waits in the outbox, with the reason.
            let state = text_until(&c, "#archive-state", 30, |t| t.contains("waiting")).await?;
            ensure!(state.starts_with("1 record"), "{state:?}");
            let error = text_until(&c, "#archive-error", 30, |t| !t.is_empty()).await?;
            ensure!(
                error.contains(&format!("the archive at {url} cannot be reached")),
                "{error:?}"
            );
            text_until(&c, "#archive-retry", 30, |t| t.starts_with("Tried ")).await?;
            ensure!(c.find(Locator::Id("archive-url")).await?.text().await? == url);

            // A value the server refuses: its words in the form, nothing set.
            type_into(&c, "observatory-code", "laq").await?;
            c.find(Locator::Id("observatory-save"))
                .await?
                .click()
                .await?;
            let refused = text_until(&c, "#observatory-error", 20, |t| !t.is_empty()).await?;
            ensure!(
                refused.contains("the observatory needs a name"),
                "{refused:?}"
            );
            type_into(&c, "observatory-name", "L'Aquila").await?;
            type_into(&c, "observatory-latitude", "42.383").await?;
            type_into(&c, "observatory-longitude", "13,317").await?;
            type_into(&c, "observatory-elevation", "682").await?;
            check_layout(&c).await?;
            full_page_screenshot(&c, TEST, "laptop-archive-down").await?;
            c.find(Locator::Id("observatory-save"))
                .await?
                .click()
                .await?;
            let line =
                text_until(&c, "#own-observatory-line", 20, |t| t.starts_with("LAQ")).await?;
            ensure!(
                line == "LAQ — L'Aquila, 42.383° N 13.317° E, 682 m",
                "{line:?}"
            );
            ensure!(c.find(Locator::Id("own-observatory-change")).await.is_ok());
            // Kept by the server (a reload shows it).
            c.refresh().await?;
            let line =
                text_until(&c, "#own-observatory-line", 20, |t| t.starts_with("LAQ")).await?;
            ensure!(line.contains("L'Aquila"), "{line:?}");

            // The archive is back: the outbox drains (the retry may be up to half a minute off).
            let archive = archive.take().context("the archive")?.restart().await;
            let state =
                text_until(&c, "#archive-state", 90, |t| t.starts_with("Everything")).await?;
            ensure!(state.contains("reached the archive"), "{state:?}");
            let delivered = c
                .find(Locator::Id("archive-delivered"))
                .await?
                .text()
                .await?;
            ensure!(
                delivered.parse::<u64>().is_ok_and(|d| d >= 1),
                "{delivered:?}"
            );
            ensure!(
                c.find(Locator::Id("archive-error")).await.is_err(),
                "no error once delivered"
            );
            check_layout(&c).await?;
            full_page_screenshot(&c, TEST, "laptop-archive-delivered").await?;
            set_viewport(&c, TABLET).await?;
            check_layout(&c).await?;
            full_page_screenshot(&c, TEST, "tablet-archive").await?;

            // An observer sees both panels and no form or button.
            c.delete_all_cookies().await?;
            log_in(&c, &server.url("/history"), "watcher", "watcher-password-1").await?;
            let line =
                text_until(&c, "#own-observatory-line", 20, |t| t.starts_with("LAQ")).await?;
            ensure!(line.contains("L'Aquila"), "{line:?}");
            text_until(&c, "#archive-state", 20, |t| t.starts_with("Everything")).await?;
            ensure!(
                c.find(Locator::Id("observatory-save")).await.is_err(),
                "an observer's form"
            );
            ensure!(
                c.find(Locator::Id("own-observatory-change")).await.is_err(),
                "an observer's Change button"
            );
            drop(archive);
            Ok(())
        })
        .await;
}
