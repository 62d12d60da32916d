//! The Coefficients page in a real browser against the simulated instrument: a broken `.def`
//! is refused in the browser with its lines named and nothing sent; a good one is written
//! after the diff and a confirmation, and the simulated instrument then holds it; a change
//! over 1 % needs the server's refusal to be confirmed; a backup is restored the same way; an
//! observer sees everything read-only. Screenshots are always saved under
//! `target/test-artifacts/browser_coefficients*/`.

use std::time::Duration;

use anyhow::{Context, bail, ensure};
use fantoccini::{Client, Locator};
use serde_json::{Value, json};
use taratura_shared::coefficients::{Coefficients, def::SEED_EXAMPLE_DEF, write_def};
use taratura_tests::browser::Browser;
use taratura_tests::client::ApiClient;
use taratura_tests::pages::{LAPTOP, TABLET, log_in, screenshot, set_viewport};
use taratura_tests::server::TaraturaServer;

/// The simulated instrument's flash, straight from the simulator.
async fn stored(admin: &ApiClient) -> anyhow::Result<Coefficients> {
    let (status, state) = admin.get("/api/simulator/state").await;
    ensure!(status == 200, "simulator state: {status} {state}");
    Ok(serde_json::from_value(
        state["stored_coefficients"].clone(),
    )?)
}

async fn writes_in_audit(admin: &ApiClient) -> usize {
    let (_, audit) = admin.get("/api/audit?limit=1000").await;
    audit
        .as_array()
        .map(|entries| {
            entries
                .iter()
                .filter(|e| e["command"] == "write_coefficients")
                .count()
        })
        .unwrap_or(0)
}

/// The server knows the instrument's set, admin holds control, and the page shows the set.
async fn open_page_in_control(
    c: &Client,
    server: &TaraturaServer,
    admin: &ApiClient,
) -> anyhow::Result<()> {
    admin
        .wait_status(Duration::from_secs(30), "coefficients known", |s| {
            s["recording"] == true && !s["coefficients"].is_null()
        })
        .await;
    let (code, body) = admin.post("/api/control/take", json!({})).await;
    ensure!(code == 200, "take control: {code} {body}");
    set_viewport(c, LAPTOP).await?;
    log_in(
        c,
        &server.url("/coefficients"),
        "admin",
        &server.admin_password,
    )
    .await?;
    c.wait()
        .at_most(Duration::from_secs(20))
        .for_element(Locator::Id("write-coefficients"))
        .await
        .context("no write button for the operator holding control")?;
    wait_for(c, "the instrument's K1x in the table", || async {
        let cell = c
            .find(Locator::Css("#coef-K1x .instrument-value"))
            .await?
            .text()
            .await?;
        Ok(cell.contains('E'))
    })
    .await
}

async fn wait_for<F, Fut>(c: &Client, what: &str, ready: F) -> anyhow::Result<()>
where
    F: Fn() -> Fut,
    Fut: std::future::Future<Output = anyhow::Result<bool>>,
{
    let _ = c;
    let mut last = String::new();
    for _ in 0..120 {
        match ready().await {
            Ok(true) => return Ok(()),
            Ok(false) => {}
            Err(e) => last = e.to_string(),
        }
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
    bail!("timed out waiting for {what} {last}")
}

async fn import(c: &Client, dir: &tempfile::TempDir, name: &str, text: &str) -> anyhow::Result<()> {
    let path = dir.path().join(name);
    std::fs::write(&path, text)?;
    c.find(Locator::Id("import-def"))
        .await?
        .send_keys(&path.display().to_string())
        .await?;
    Ok(())
}

/// Clicks `#id` once it is there.
async fn click(c: &Client, id: &str) -> anyhow::Result<()> {
    c.wait()
        .at_most(Duration::from_secs(20))
        .for_element(Locator::Id(id))
        .await
        .with_context(|| format!("no #{id}"))?
        .click()
        .await?;
    Ok(())
}

async fn wait_id(c: &Client, id: &str, timeout_s: u64) -> anyhow::Result<String> {
    Ok(c.wait()
        .at_most(Duration::from_secs(timeout_s))
        .for_element(Locator::Id(id))
        .await
        .with_context(|| format!("#{id} never appeared"))?
        .text()
        .await?)
}

#[tokio::test]
async fn a_broken_def_is_refused_in_the_browser_naming_its_lines_and_nothing_is_sent() {
    const TEST: &str = "browser_coefficients_broken_def";
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    let files = tempfile::tempdir().expect("a temporary folder");
    let browser = Browser::start(TEST).await;
    browser
        .check(|c| async move {
            open_page_in_control(&c, &server, &admin).await?;
            let before = stored(&admin).await?;
            let writes_before = writes_in_audit(&admin).await;

            // A bad number on line 2 and a file cut short after line 9.
            let broken: String = SEED_EXAMPLE_DEF
                .replace("K1y= 2.17790079116821E+0000", "K1y= 2.1779OO79E+0000")
                .lines()
                .take(9)
                .map(|l| format!("{l}\r\n"))
                .collect();
            import(&c, &files, "broken.def", &broken).await?;
            let errors = wait_id(&c, "import-errors", 10).await?;
            ensure!(errors.contains("broken.def"), "errors {errors:?}");
            ensure!(
                errors.contains("Line 2") && errors.contains("K1y"),
                "line 2 not named: {errors:?}"
            );
            ensure!(
                errors.contains("KTE0") && errors.contains("KVBAT") && errors.contains("line 9"),
                "the missing keys and the last line are not named: {errors:?}"
            );
            ensure!(errors.contains("nothing was sent"), "{errors:?}");
            let origin = c.find(Locator::Id("prepared-origin")).await?.text().await?;
            ensure!(
                origin.contains("instrument"),
                "the broken file was loaded: {origin:?}"
            );
            let write_disabled = c
                .find(Locator::Id("write-coefficients"))
                .await?
                .attr("disabled")
                .await?;
            ensure!(
                write_disabled.is_some(),
                "writing is offered after a broken import"
            );
            screenshot(&c, TEST, "coefficients-broken-def-laptop").await?;
            set_viewport(&c, TABLET).await?;
            screenshot(&c, TEST, "coefficients-broken-def-tablet").await?;

            tokio::time::sleep(Duration::from_secs(1)).await;
            ensure!(
                writes_in_audit(&admin).await == writes_before,
                "a write reached the server"
            );
            ensure!(
                stored(&admin).await? == before,
                "the instrument's coefficients changed"
            );
            Ok(())
        })
        .await;
}

#[tokio::test]
async fn a_good_def_is_written_after_the_diff_and_confirmation_and_a_backup_restores() {
    const TEST: &str = "browser_coefficients_write";
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    let files = tempfile::tempdir().expect("a temporary folder");
    let browser = Browser::start(TEST).await;
    browser
        .check(|c| async move {
            open_page_in_control(&c, &server, &admin).await?;
            let original = stored(&admin).await?;

            // A calibration's result: K1x +200 ppm, K2z −150 ppm.
            let mut calibrated = original;
            calibrated.k1x *= 1.0 + 200e-6;
            calibrated.k2z *= 1.0 - 150e-6;
            let text = write_def(&calibrated)?;
            import(&c, &files, "calibrated.def", &text).await?;
            wait_for(&c, "the file in the editor", || async {
                Ok(c.find(Locator::Id("prepared-origin"))
                    .await?
                    .text()
                    .await?
                    .contains("calibrated.def"))
            })
            .await?;
            let change = c
                .find(Locator::Css("#coef-K1x .change"))
                .await?
                .text()
                .await?;
            ensure!(
                change.contains("ppm") && change.starts_with('+'),
                "K1x change {change:?}"
            );
            click(&c, "write-coefficients").await?;
            let diff = wait_id(&c, "write-diff", 10).await?;
            ensure!(
                diff.contains("K1x") && diff.contains("K2z") && !diff.contains("K1y"),
                "diff {diff:?}"
            );
            let rows = c
                .find_all(Locator::Css("#write-diff tbody tr"))
                .await?
                .len();
            ensure!(rows == 2, "{rows} rows in the diff");
            screenshot(&c, TEST, "coefficients-confirm-laptop").await?;
            set_viewport(&c, TABLET).await?;
            screenshot(&c, TEST, "coefficients-confirm-tablet").await?;
            set_viewport(&c, LAPTOP).await?;
            click(&c, "confirm-write").await?;
            let done = wait_id(&c, "write-done", 30).await?;
            ensure!(done.contains("backup"), "done {done:?}");
            let expected = Coefficients::from_protocol_block(calibrated.to_protocol_block());
            ensure!(
                stored(&admin).await? == expected,
                "the instrument does not hold the file"
            );
            click(&c, "close-write").await?;

            // A change over 1 % typed by hand: the server refuses until it is confirmed.
            let field = c.find(Locator::Css("#coef-K1y input")).await?;
            field.clear().await?;
            field
                .send_keys(&format!("{:e}", original.k1y * 1.05))
                .await?;
            click(&c, "write-coefficients").await?;
            wait_id(&c, "write-diff", 10).await?;
            click(&c, "confirm-write").await?;
            let refused = wait_id(&c, "write-refused", 30).await?;
            ensure!(
                refused.contains("more than 1 %") && refused.contains("K1y"),
                "refusal {refused:?}"
            );
            ensure!(
                stored(&admin).await? == expected,
                "written before the confirmation"
            );
            screenshot(&c, TEST, "coefficients-large-change").await?;
            click(&c, "confirm-large-change").await?;
            wait_id(&c, "write-done", 30).await?;
            ensure!(
                (stored(&admin).await?.k1y - original.k1y * 1.05).abs() < 1e-5,
                "the confirmed large change is not on the instrument"
            );
            click(&c, "close-write").await?;

            // Restore the backup taken before the first write: the original set again.
            let (_, snapshots) = admin.get("/api/coefficients/snapshots").await;
            let first_backup = snapshots
                .as_array()
                .and_then(|list| list.iter().map(|s| s["id"].as_i64().unwrap_or(0)).min())
                .context("no backups listed")?;
            let restore = c
                .wait()
                .at_most(Duration::from_secs(10))
                .for_element(Locator::Css(&format!(
                    "#snapshot-{first_backup} button.restore"
                )))
                .await
                .context("no restore button for the first backup")?;
            restore.click().await?;
            wait_id(&c, "write-diff", 10).await?;
            click(&c, "confirm-write").await?;
            // Undoing the +5 % is itself a change over 1 %.
            click(&c, "confirm-large-change").await?;
            wait_id(&c, "write-done", 30).await?;
            ensure!(
                stored(&admin).await? == original,
                "the restore did not bring back the original set"
            );
            let (_, audit) = admin.get("/api/audit?limit=100").await;
            let notes: Vec<Value> = audit
                .as_array()
                .map(|a| {
                    a.iter()
                        .filter(|e| e["command"] == "write_coefficients" && e["ok"] == true)
                        .map(|e| e["arguments"]["note"].clone())
                        .collect()
                })
                .unwrap_or_default();
            ensure!(
                notes
                    .iter()
                    .any(|n| n.as_str().is_some_and(|n| n.contains("calibrated.def")))
                    && notes.iter().any(|n| n
                        .as_str()
                        .is_some_and(|n| n.contains(&format!("backup {first_backup}")))),
                "audit notes {notes:?}"
            );
            Ok(())
        })
        .await;
}

#[tokio::test]
async fn an_observer_sees_the_coefficients_read_only() {
    const TEST: &str = "browser_coefficients_observer";
    let server = TaraturaServer::simulated(10.0, &[]).await;
    server.add_user("olga", "observer", "olga-password");
    let admin = server.admin().await;
    admin
        .wait_status(Duration::from_secs(30), "coefficients known", |s| {
            !s["coefficients"].is_null()
        })
        .await;
    let browser = Browser::start(TEST).await;
    let url = server.url("/coefficients");
    browser
        .check(|c| async move {
            set_viewport(&c, LAPTOP).await?;
            log_in(&c, &url, "olga", "olga-password").await?;
            wait_for(&c, "the instrument's values", || async {
                Ok(c.find(Locator::Css("#coef-K1x .instrument-value"))
                    .await?
                    .text()
                    .await?
                    .contains('E'))
            })
            .await?;
            let note = c.find(Locator::Id("access-note")).await?.text().await?;
            ensure!(note.contains("read-only"), "access note {note:?}");
            for id in [
                "write-coefficients",
                "read-coefficients",
                "import-def",
                "take-control",
            ] {
                ensure!(
                    c.find_all(Locator::Id(id)).await?.is_empty(),
                    "an observer sees #{id}"
                );
            }
            ensure!(
                c.find_all(Locator::Css("button.restore")).await?.is_empty(),
                "an observer may restore"
            );
            let readonly = c
                .find(Locator::Css("#coef-K1x input"))
                .await?
                .attr("readonly")
                .await?;
            ensure!(readonly.is_some(), "an observer can edit K1x");
            ensure!(
                !c.find_all(Locator::Id("export-def")).await?.is_empty(),
                "no export for an observer"
            );
            screenshot(&c, TEST, "coefficients-observer").await?;
            Ok(())
        })
        .await;
}
