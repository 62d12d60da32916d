//! The live page in a real browser against the simulated instrument: log in through the form,
//! then the page shows the link, the DAC codes and a moving reading per axis, drawn as plots.

use std::time::Duration;

use anyhow::{Context, ensure};
use fantoccini::Locator;
use taratura_tests::browser::Browser;
use taratura_tests::server::TaraturaServer;

#[tokio::test]
async fn an_observer_logs_in_and_watches_the_live_data() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    server.add_user("olga", "observer", "olga-password");
    let browser = Browser::start("browser_live").await;
    let url = server.url("/");
    browser
        .check(|c| async move {
            c.goto(&url).await?;
            let form = c
                .wait()
                .at_most(Duration::from_secs(20))
                .for_element(Locator::Css("form#login"))
                .await
                .context("no login form for a visitor")?;
            form.find(Locator::Css("input[name='name']")).await?.send_keys("olga").await?;
            form.find(Locator::Css("input[name='password']")).await?.send_keys("olga-password").await?;
            form.find(Locator::Css("button[type='submit']")).await?.click().await?;

            let user = c
                .wait()
                .at_most(Duration::from_secs(20))
                .for_element(Locator::Id("current-user"))
                .await
                .context("not logged in after the form")?
                .text()
                .await?;
            ensure!(user.contains("olga") && user.contains("observer"), "user bar {user:?}");

            // Live values arrive and change: the Z reading is a number in nT.
            let mut readings = Vec::new();
            for _ in 0..40 {
                let text = c.find(Locator::Id("reading-z")).await?.text().await?;
                if text.ends_with("nT") && !readings.contains(&text) {
                    readings.push(text);
                }
                if readings.len() >= 2 {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(250)).await;
            }
            ensure!(readings.len() >= 2, "the Z reading did not update: {readings:?}");
            let link = c.find(Locator::Id("link-state")).await?.text().await?;
            ensure!(link.contains("connected since"), "link {link:?}");
            let dac = c.find(Locator::Id("dac")).await?.text().await?;
            ensure!(dac.split('/').count() == 3, "DAC codes {dac:?}");
            let canvases = c.find_all(Locator::Css("#charts canvas")).await?;
            ensure!(canvases.len() == 3, "{} plots", canvases.len());
            // The plot is drawn: the canvas is not blank.
            let painted: bool = c
                .execute(
                    "const c = document.querySelector('#charts canvas');\
                     const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;\
                     for (let i = 0; i < d.length; i += 4) { if (d[i] < 128 && d[i+3] > 0) return true; }\
                     return false;",
                    vec![],
                )
                .await?
                .as_bool()
                .unwrap_or(false);
            ensure!(painted, "the Z plot canvas is blank");
            Ok(())
        })
        .await;
}
