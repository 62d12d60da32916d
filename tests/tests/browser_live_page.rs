//! The Live page in a real browser against the simulated instruments: readings in large digits
//! to 0.01 nT, DAC codes, the reference F plot painted, the span buttons, and a red banner at
//! the top when the instrument link breaks, gone once the server has reopened the port.
//! Screenshots at laptop and tablet sizes are always saved under
//! `target/test-artifacts/browser_live_page/`.

use std::time::Duration;

use anyhow::{Context, bail, ensure};
use fantoccini::{Client, Locator};
use serde_json::json;
use taratura_tests::browser::Browser;
use taratura_tests::pages::{LAPTOP, TABLET, canvas_has_colour, log_in, screenshot, set_viewport};
use taratura_tests::server::TaraturaServer;

const TEST: &str = "browser_live_page";

async fn text(c: &Client, id: &str) -> anyhow::Result<String> {
    Ok(c.find(Locator::Id(id)).await?.text().await?)
}

/// Waits until `ready` holds for the text of `#id`.
async fn wait_text(
    c: &Client,
    id: &str,
    what: &str,
    ready: impl Fn(&str) -> bool,
) -> anyhow::Result<String> {
    let mut last = String::new();
    for _ in 0..120 {
        if let Ok(element) = c.find(Locator::Id(id)).await {
            last = element.text().await.unwrap_or_default();
            if ready(&last) {
                return Ok(last);
            }
        }
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
    bail!("timed out waiting for {what}: #{id} says {last:?}")
}

/// `+12.34 nT`, `−20 123.45 nT`: a signed number with two decimals, then the unit.
fn is_reading(text: &str) -> bool {
    let Some(number) = text.strip_suffix(" nT") else {
        return false;
    };
    let number: String = number
        .chars()
        .filter(|c| !c.is_whitespace() && *c != '\u{202f}')
        .collect();
    (number.starts_with('+') || number.starts_with('-'))
        && number
            .split_once('.')
            .is_some_and(|(_, decimals)| decimals.len() == 2)
        && number[1..]
            .replace('.', "")
            .chars()
            .all(|c| c.is_ascii_digit())
}

#[test]
fn readings_look_like_readings() {
    assert!(is_reading("+12.34 nT"));
    assert!(is_reading("-20\u{202f}123.45 nT"));
    assert!(!is_reading("—"));
    assert!(!is_reading("+12.3 nT"));
}

#[tokio::test]
async fn the_live_page_shows_readings_the_reference_plot_and_a_banner_while_the_link_is_broken() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    let browser = Browser::start(TEST).await;
    let url = server.url("/");
    let password = server.admin_password.clone();
    browser
        .check(|c| async move {
            set_viewport(&c, LAPTOP).await?;
            log_in(&c, &url, "admin", &password).await?;

            // Readings in large digits, to 0.01 nT, and they move.
            let first = wait_text(&c, "reading-z", "a Z reading", is_reading).await?;
            wait_text(&c, "reading-z", "a new Z reading", |t| is_reading(t) && t != first).await?;
            for id in ["reading-x", "reading-y"] {
                let reading = text(&c, id).await?;
                ensure!(is_reading(&reading), "#{id} {reading:?}");
            }
            let size: f64 = c
                .execute(
                    "return parseFloat(getComputedStyle(document.getElementById('reading-z')).fontSize);",
                    vec![],
                )
                .await?
                .as_f64()
                .unwrap_or(0.0);
            ensure!(size >= 24.0, "the readings are {size} px: not large digits");
            let dac = text(&c, "dac").await?;
            ensure!(
                dac.split(" / ").count() == 3
                    && dac.split(" / ").all(|code| code.trim().parse::<i32>().is_ok()),
                "DAC codes {dac:?}"
            );
            let link = text(&c, "link-state").await?;
            ensure!(link.contains("connected since") && link.contains("UT"), "link {link:?}");
            let counters = text(&c, "counters").await?;
            ensure!(counters.split(" · ").count() == 4, "counters {counters:?}");

            // The reference F arrives and its plot is painted in its own colour.
            wait_text(&c, "reference-f", "a reference F", |t| t.ends_with("nT") && t.contains('.')).await?;
            let mut painted = false;
            for _ in 0..40 {
                if canvas_has_colour(&c, "#reference-plot", (0x5a, 0x3e, 0x99), 30).await? {
                    painted = true;
                    break;
                }
                tokio::time::sleep(Duration::from_millis(250)).await;
            }
            ensure!(painted, "the reference F plot has no trace");
            for (axis, rgb) in [("x", (0xb3, 0x26, 0x1e)), ("y", (0x1d, 0x7a, 0x3a)), ("z", (0x0f, 0x5f, 0xa8))] {
                ensure!(
                    canvas_has_colour(&c, &format!("#plot-{axis}"), rgb, 30).await?,
                    "the {axis} plot has no trace"
                );
            }
            ensure!(
                c.find_all(Locator::Css("#link-banner.broken")).await?.is_empty(),
                "a broken-link banner while everything works"
            );
            screenshot(&c, TEST, "live-laptop").await?;

            // Another span redraws from the history kept in the browser.
            c.find(Locator::Id("span-10min")).await?.click().await?;
            tokio::time::sleep(Duration::from_millis(500)).await;
            let pressed = c
                .find(Locator::Id("span-10min"))
                .await?
                .attr("aria-pressed")
                .await?;
            ensure!(pressed.as_deref() == Some("true"), "10 min not pressed: {pressed:?}");
            ensure!(
                canvas_has_colour(&c, "#plot-z", (0x0f, 0x5f, 0xa8), 30).await?,
                "the Z plot is blank over 10 min"
            );
            c.find(Locator::Id("quantity-field")).await?.click().await?;
            set_viewport(&c, TABLET).await?;
            screenshot(&c, TEST, "live-tablet").await?;
            set_viewport(&c, LAPTOP).await?;

            // The instrument's port disappears for a few seconds: a red banner at the top.
            let (status, body) = admin
                .post("/api/simulator/fault", json!({"kind": "hang_up", "seconds": 4}))
                .await;
            ensure!(status == 200, "fault refused: {status} {body}");
            let banner = c
                .wait()
                .at_most(Duration::from_secs(15))
                .for_element(Locator::Css("#link-banner.broken"))
                .await
                .context("no red banner while the instrument's port is gone")?;
            let words = banner.text().await?;
            ensure!(words.contains("Instrument link broken") || words.contains("No data from the instrument"), "banner {words:?}");
            let top: f64 = c
                .execute("return document.getElementById('link-banner').getBoundingClientRect().top;", vec![])
                .await?
                .as_f64()
                .unwrap_or(-1.0);
            ensure!((0.0..=80.0).contains(&top), "the banner is not at the top of the page: {top} px");
            let colour = c
                .execute("return getComputedStyle(document.getElementById('link-banner')).backgroundColor;", vec![])
                .await?;
            ensure!(colour == json!("rgb(179, 38, 30)"), "banner colour {colour}");
            screenshot(&c, TEST, "live-link-broken").await?;

            // The server reopens the port by itself; the banner goes and data move again.
            let mut gone = false;
            for _ in 0..120 {
                if c.find_all(Locator::Css("#link-banner.broken")).await?.is_empty() {
                    gone = true;
                    break;
                }
                tokio::time::sleep(Duration::from_millis(250)).await;
            }
            ensure!(gone, "the banner stayed after the port came back");
            let after = text(&c, "reading-z").await?;
            wait_text(&c, "reading-z", "readings after the recovery", |t| is_reading(t) && t != after).await?;
            let link = text(&c, "link-state").await?;
            ensure!(link.contains("connected since"), "link after recovery {link:?}");
            Ok(())
        })
        .await;
}
