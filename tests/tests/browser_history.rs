//! The History page in a real browser: an instrument calibrated three times (through the
//! session API against the simulator, as a script would) is found by its serial number; its
//! timeline lists the set read on connecting, the sets the sessions wrote and the sessions;
//! the K1 trend is drawn; two sets are compared in ppm; a session's record opens, survives a
//! reload, and links to its certificate, which prints on A4 without clipped numbers.
//! Screenshots are saved under `target/test-artifacts/browser_history/`.

use std::time::Duration;

use anyhow::{Context, ensure};
use fantoccini::{Client, Locator};
use serde_json::json;
use taratura_tests::browser::Browser;
use taratura_tests::calibration::Operator;
use taratura_tests::pages::{
    LAPTOP, TABLET, canvas_has_colour, check_layout, check_tables_fit, full_page_screenshot,
    log_in, set_viewport,
};
use taratura_tests::server::TaraturaServer;

const TEST: &str = "browser_history";

async fn element_text(c: &Client, css: &str) -> anyhow::Result<String> {
    let element = c
        .wait()
        .at_most(Duration::from_secs(20))
        .for_element(Locator::Css(css))
        .await
        .with_context(|| format!("{css} never appeared"))?;
    Ok(element.text().await?)
}

async fn count(c: &Client, css: &str) -> anyhow::Result<usize> {
    Ok(c.find_all(Locator::Css(css)).await?.len())
}

#[tokio::test]
async fn an_instrument_calibrated_three_times_shows_its_trend_and_certificate() {
    let server = TaraturaServer::simulated(
        40.0,
        &["--observatory", "LAQ", "--observatory-name", "L'Aquila"],
    )
    .await;
    let admin = server.admin().await;
    admin
        .wait_status(Duration::from_secs(60), "coefficients read", |s| {
            !s["coefficients"].is_null()
        })
        .await;
    // Three calibrations of Z (K1 and K2), one after the other.
    let mut sessions = Vec::new();
    for body in [
        json!({"k1_axes": ["z"], "k2_axes": ["z"], "check_field_before_start": false,
               "comparison": false, "site_difference": {"delta_f_nt": 0.0, "u_nt": 0.1}}),
        json!({"k1_axes": ["z"], "k2_axes": ["z"], "check_field_before_start": false,
               "comparison": false, "site_difference": {"delta_f_nt": 0.0, "u_nt": 0.1}}),
        json!({"k1_axes": ["z"], "k2_axes": ["z"], "check_field_before_start": false,
               "comparison": false, "site_difference": {"delta_f_nt": 0.0, "u_nt": 0.1}}),
    ] {
        let (mut op, _) = Operator::start(&admin, body).await;
        let end = op.run_to_end().await;
        assert_eq!(end["status"], "done", "{}", end["step"]);
        sessions.push(op.id);
    }
    let (_, instruments) = admin.get("/api/instruments").await;
    let serial = instruments[0]["serial_number"].as_u64().expect("serial");
    let (_, sets) = admin
        .get(&format!("/api/instruments/{serial}/coefficients"))
        .await;
    let set_count = sets.as_array().map_or(0, Vec::len);
    assert!(set_count >= 4, "the read set and three written: {sets}");
    let last_session = *sessions.last().expect("sessions");

    let browser = Browser::start(TEST).await;
    browser
        .check(|c| async move {
            set_viewport(&c, LAPTOP).await?;
            // Logged out, the page says why it shows nothing, in the server's words.
            c.goto(&server.url("/history")).await?;
            let refusal = c
                .wait()
                .at_most(Duration::from_secs(20))
                .for_element(Locator::Css("p.bad[role='alert']"))
                .await
                .context("no word on the logged-out History page")?
                .text()
                .await?;
            ensure!(
                refusal.contains("not logged in") && !refusal.contains("HTTP 401"),
                "the logged-out History page says {refusal:?}"
            );
            log_in(&c, &server.url("/history"), "admin", &server.admin_password).await?;
            // Found by its serial number, opened.
            c.wait()
                .at_most(Duration::from_secs(20))
                .for_element(Locator::Id("history-serial"))
                .await?
                .send_keys(&serial.to_string())
                .await?;
            c.find(Locator::Id("history-find")).await?.click().await?;
            let row = element_text(&c, &format!("tr[data-serial='{serial}']")).await?;
            ensure!(row.contains("LAQ"), "the instrument's row: {row:?}");
            c.find(Locator::Css(&format!(
                "tr[data-serial='{serial}'] button.open-instrument"
            )))
            .await?
            .click()
            .await?;
            element_text(&c, "#history-timeline").await?;
            ensure!(
                count(&c, "#history-timeline tr.set").await? == set_count,
                "every set in the timeline"
            );
            ensure!(
                count(&c, "#history-timeline tr.session").await? == 3,
                "three sessions"
            );
            ensure!(
                count(&c, "#history-timeline tr.set[data-kind='calibration']").await? >= 3,
                "the sets the calibrations wrote"
            );
            // The trend of K1z is drawn in Z's colour; the difference of the first and last
            // sets names K1z in ppm.
            tokio::time::sleep(Duration::from_millis(500)).await;
            ensure!(
                canvas_has_colour(&c, "#trend-k1", (0x0f, 0x5f, 0xa8), 100).await?,
                "no K1z trend drawn"
            );
            let k1z = element_text(&c, "#set-diff tr[data-key='K1z'] td.diff").await?;
            ensure!(k1z.ends_with("ppm"), "K1z difference {k1z:?}");
            ensure!(
                count(&c, "#set-diff tr.changed").await? >= 1,
                "changed coefficients marked"
            );
            check_layout(&c).await?;
            check_tables_fit(&c).await?;
            full_page_screenshot(&c, TEST, "laptop-instrument").await?;

            // A session's record, kept across a reload (the address names it).
            c.find(Locator::Css(&format!(
                "tr[data-session='{last_session}'] button.open-session"
            )))
            .await?
            .click()
            .await?;
            element_text(&c, "#session-record dl.session-facts").await?;
            element_text(&c, "#session-record #k1-results").await?;
            let url = c.current_url().await?;
            ensure!(
                url.as_str().contains(&format!("session={last_session}")),
                "the address names the session: {url}"
            );
            c.refresh().await?;
            let facts = element_text(&c, "#session-record dl.session-facts").await?;
            ensure!(facts.contains("admin"), "after the reload: {facts:?}");
            check_layout(&c).await?;
            full_page_screenshot(&c, TEST, "laptop-session").await?;
            set_viewport(&c, TABLET).await?;
            check_layout(&c).await?;
            check_tables_fit(&c).await?;
            full_page_screenshot(&c, TEST, "tablet-session").await?;

            // The certificate it links to.
            let href = c
                .find(Locator::Id("certificate-link"))
                .await?
                .attr("href")
                .await?
                .context("the certificate link")?;
            set_viewport(&c, (794, 1123)).await?; // A4 at 96 dpi
            c.goto(&server.url(&href)).await?;
            let title = element_text(&c, "h1").await?;
            ensure!(title == "LEMI-025 calibration certificate", "{title:?}");
            ensure!(
                count(&c, "section.part1 tr[data-axis='Z']").await? == 2,
                "K1 of Z"
            );
            check_layout(&c).await?;
            check_tables_fit(&c).await?;
            full_page_screenshot(&c, TEST, "certificate-a4").await?;
            Ok(())
        })
        .await;
}
