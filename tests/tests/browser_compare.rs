//! The Compare page in a real browser against the real binary: a real BOU day (the USGS
//! minute file of January 2016) against a copy whose H is scaled by 1.0005 and shifted by
//! 3 nT shows the known ratio in its table, within the error it states, and the same numbers
//! as the shared core computes natively, with the clock shift it finds (none) and, asked to,
//! the clocks aligned before the fit; a day the server recorded from the simulator,
//! compared with a few minutes of itself, is said to be not resolvable rather than precise;
//! a file that is not IAGA-2002 and two days that do not overlap get a clear message.
//! Screenshots are saved under `target/test-artifacts/browser_compare*/`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, bail, ensure};
use chrono::NaiveDate;
use fantoccini::{Client, Locator};
use taratura_shared::comparison::compare_iaga;
use taratura_shared::iaga::{IagaFile, IagaValue, parse_iaga, write_iaga};
use taratura_tests::browser::Browser;
use taratura_tests::pages::{
    LAPTOP, TABLET, canvas_has_colour, check_layout, full_page_screenshot, log_in, set_viewport,
};
use taratura_tests::server::TaraturaServer;

const SCALE: f64 = 1.0005;
const SHIFT_NT: f64 = 3.0;

fn month() -> IagaFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/usgs/BOU201601vmin.min");
    let bytes = std::fs::read(&path).expect("the BOU month file");
    parse_iaga(&bytes).expect("a valid IAGA-2002 file")
}

/// One UT day of the month file.
fn day(month: &IagaFile, date: NaiveDate) -> IagaFile {
    IagaFile {
        header: month.header.clone(),
        records: month
            .records
            .iter()
            .filter(|r| r.time.date() == date)
            .cloned()
            .collect(),
    }
}

/// The copy a mis-scaled candidate would record: H·1.0005 + 3 nT, rounded to the format's
/// 0.01 nT like any IAGA-2002 file.
fn scaled_h(file: &IagaFile) -> IagaFile {
    let mut copy = file.clone();
    for record in &mut copy.records {
        if let Some(h) = record.values[0].value() {
            record.values[0] =
                IagaValue::from_number(((h * SCALE + SHIFT_NT) * 100.0).round() / 100.0);
        }
    }
    copy
}

fn write(dir: &Path, name: &str, file: &IagaFile) -> PathBuf {
    let path = dir.join(name);
    let text = write_iaga(&file.header, &file.records).expect("writable");
    std::fs::write(&path, text).expect("written");
    path
}

async fn upload(c: &Client, id: &str, path: &Path) -> anyhow::Result<()> {
    c.wait()
        .at_most(Duration::from_secs(20))
        .for_element(Locator::Id(id))
        .await
        .with_context(|| format!("no #{id}"))?
        .send_keys(&path.display().to_string())
        .await?;
    Ok(())
}

async fn text_of(c: &Client, css: &str, timeout_s: u64) -> anyhow::Result<String> {
    let element = c
        .wait()
        .at_most(Duration::from_secs(timeout_s))
        .for_element(Locator::Css(css))
        .await
        .with_context(|| format!("{css} never appeared"))?;
    Ok(element.text().await?)
}

/// The `n`-th number in `text` (signs and decimals kept).
fn number(text: &str, n: usize) -> Option<f64> {
    text.split(|ch: char| !(ch.is_ascii_digit() || ch == '.' || ch == '-' || ch == '+'))
        .filter(|s| s.chars().any(|ch| ch.is_ascii_digit()))
        .nth(n)?
        .parse()
        .ok()
}

#[tokio::test]
async fn a_real_day_against_a_scaled_copy_shows_the_known_ratio() {
    const TEST: &str = "browser_compare_bou";
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let files = tempfile::tempdir().expect("a temporary folder");
    let month = month();
    let date = NaiveDate::from_ymd_opt(2016, 1, 2).expect("date");
    let reference = day(&month, date);
    let candidate = scaled_h(&reference);
    // The shared core, natively: what the page must show.
    let native = compare_iaga(&reference, &candidate, &[]).expect("comparable");
    let h = native
        .elements
        .iter()
        .find(|e| e.candidate_element == "H")
        .expect("H compared")
        .stats
        .clone();
    ensure_known_ratio(h.scale_ratio, h.scale_ratio_std_error)
        .expect("the core recovers the ratio");
    let reference_path = write(files.path(), "BOU20160102vmin.min", &reference);
    let candidate_path = write(files.path(), "LEM20160102_scaled.min", &candidate);
    let other_day = write(
        files.path(),
        "BOU20160105vmin.min",
        &day(&month, NaiveDate::from_ymd_opt(2016, 1, 5).expect("date")),
    );
    let not_iaga = files.path().join("notes.min");
    std::fs::write(&not_iaga, "this is not an IAGA-2002 file\n").expect("written");

    let browser = Browser::start(TEST).await;
    browser
        .check(|c| async move {
            set_viewport(&c, LAPTOP).await?;
            log_in(&c, &server.url("/compare"), "admin", &server.admin_password).await?;

            // Before: the scaled copy against the real day.
            upload(&c, "before-reference-file", &reference_path).await?;
            upload(&c, "before-candidate-file", &candidate_path).await?;
            let row = text_of(&c, "#before-stats tr[data-element='H']", 20).await?;
            let ratio_cell = text_of(&c, "#before-stats tr[data-element='H'] td.ratio", 5).await?;
            let ppm_cell = text_of(&c, "#before-stats tr[data-element='H'] td.ppm", 5).await?;
            let shown: f64 = ratio_cell
                .trim()
                .parse()
                .with_context(|| format!("ratio cell {ratio_cell:?} in {row:?}"))?;
            ensure!(
                (shown - h.scale_ratio).abs() < 1e-7,
                "the page shows {shown}, the core computes {}",
                h.scale_ratio
            );
            let ppm = number(&ppm_cell, 0).context("ppm")?;
            let ppm_error = number(&ppm_cell, 1).context("ppm error")?;
            ensure!(
                (ppm - 500.0).abs() <= 2.0 * ppm_error + 1.0,
                "{ppm} ± {ppm_error} ppm does not hold the true 500 ppm"
            );
            let verdict = text_of(&c, "#before-stats tr[data-verdict='H']", 5).await?;
            ensure!(
                verdict.starts_with("resolved"),
                "the verdict is missing: {verdict:?}"
            );
            let mean_cell =
                text_of(&c, "#before-stats tr[data-element='H'] td:nth-child(3)", 5).await?;
            let mean = number(&mean_cell, 0).context("mean")?;
            ensure!(
                (mean - h.mean_difference).abs() < 0.006,
                "mean difference {mean} on the page, {} in the core",
                h.mean_difference
            );
            // The clock shift the core finds: none, the copy keeps the reference's times.
            let shift_cell = text_of(&c, "#before-stats tr[data-element='H'] td.shift", 5).await?;
            let shown_shift = number(&shift_cell, 0).context("shift")?;
            let core_shift = h.time_shift_s.context("the core finds a shift")?;
            let shift_error = h.time_shift_std_error_s.context("and its error")?;
            ensure!(
                (shown_shift - core_shift).abs() < 0.006,
                "the page shows a shift of {shift_cell:?}, the core {core_shift}"
            );
            ensure!(
                core_shift.abs() <= 2.0 * shift_error && shift_error < 6.0,
                "a copy on the same clock shows {core_shift} ± {shift_error} s"
            );
            // Asked to, the page moves the candidate by it before the fit, and says so.
            c.find(Locator::Id("before-align-time"))
                .await?
                .click()
                .await?;
            let mut aligned = String::new();
            for _ in 0..50 {
                aligned = text_of(&c, "#before-stats tr[data-verdict='H']", 5).await?;
                if aligned.contains("was moved by it before the fit") {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
            ensure!(
                aligned.contains("was moved by it before the fit"),
                "aligning the clocks is not said: {aligned:?}"
            );
            c.find(Locator::Id("before-align-time"))
                .await?
                .click()
                .await?;
            // The plots are painted: the candidate's trace and the difference.
            for (selector, rgb) in [
                ("#before-overlay-H", (0xb3, 0x26, 0x1e)),
                ("#before-overlay-H", (0x1c, 0x23, 0x30)),
                ("#before-difference-H", (0x0f, 0x5f, 0xa8)),
            ] {
                ensure!(
                    canvas_has_colour(&c, selector, rgb, 200).await?,
                    "{selector} has no trace of {rgb:?}"
                );
            }
            // The summary shows the before side.
            let summary =
                text_of(&c, "#before-after tr[data-element='H'] .before-ratio", 5).await?;
            ensure!(summary.contains("ppm"), "summary {summary:?}");
            check_layout(&c).await?;
            full_page_screenshot(&c, TEST, "laptop-before").await?;

            // After: a file that is not IAGA-2002, then a day that does not overlap.
            upload(&c, "after-reference-file", &not_iaga).await?;
            let error = text_of(&c, "#after .source .bad", 10).await?;
            ensure!(
                error.contains("notes.min"),
                "the bad file is not named: {error:?}"
            );
            upload(&c, "after-reference-file", &other_day).await?;
            upload(&c, "after-candidate-file", &candidate_path).await?;
            let mismatch = text_of(&c, "#after-error", 20).await?;
            ensure!(
                mismatch.to_lowercase().contains("overlap"),
                "no word about the days not overlapping: {mismatch:?}"
            );
            set_viewport(&c, TABLET).await?;
            check_layout(&c).await?;
            full_page_screenshot(&c, TEST, "tablet").await?;
            Ok(())
        })
        .await;
}

fn ensure_known_ratio(ratio: f64, std_error: f64) -> anyhow::Result<()> {
    if (ratio - SCALE).abs() > 2.0 * std_error {
        bail!("ratio {ratio} ± {std_error} misses {SCALE}");
    }
    Ok(())
}

#[tokio::test]
async fn a_recorded_day_is_converted_by_the_server_and_a_short_span_is_not_resolvable() {
    const TEST: &str = "browser_compare_recording";
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    admin
        .wait_status(Duration::from_secs(30), "recording", |s| {
            s["recording"] == true
        })
        .await;
    // Two instrument minutes recorded.
    admin
        .wait_instrument_seconds(120, Duration::from_secs(60))
        .await;
    let (code, days) = admin.get("/api/recordings").await;
    assert_eq!(code, 200, "{days}");
    let name = days[0]["name"]
        .as_str()
        .expect("a recorded day")
        .to_string();
    assert_eq!(days[0]["recording"], true, "{days}");
    // The reference: the server's own 1-second conversion of the day, as a file.
    let (code, text) = admin
        .get_text(&format!(
            "/api/recordings/{name}/iaga2002?cadence=1s&station=LAQ"
        ))
        .await;
    assert_eq!(code, 200, "{text}");
    let converted = parse_iaga(text.as_bytes()).expect("the server writes valid IAGA-2002");
    assert!(
        converted.records.len() > 30,
        "{} records",
        converted.records.len()
    );
    let files = tempfile::tempdir().expect("a temporary folder");
    let reference_path = write(files.path(), "LAQ-reference.sec", &converted);
    let (code, bad) = admin
        .get_text(&format!("/api/recordings/{name}/iaga2002?cadence=5s"))
        .await;
    assert_eq!(code, 400, "{bad}");
    assert!(bad.contains("1s or 1min"), "{bad}");
    let (code, missing) = admin
        .get_text("/api/recordings/..%2F..%2Fetc%2Fpasswd/iaga2002?cadence=1s")
        .await;
    assert_eq!(code, 404, "{missing}");

    let browser = Browser::start(TEST).await;
    browser
        .check(|c| async move {
            set_viewport(&c, LAPTOP).await?;
            log_in(&c, &server.url("/compare"), "admin", &server.admin_password).await?;
            upload(&c, "before-reference-file", &reference_path).await?;
            // The recorded day, converted by the server at the reference's 1 s cadence.
            let select = c
                .wait()
                .at_most(Duration::from_secs(20))
                .for_element(Locator::Css(&format!(
                    "#before-recording option[value='{name}']"
                )))
                .await
                .context("the recorded day is not offered")?;
            select.click().await?;
            let row = text_of(&c, "#before-stats tbody tr", 30).await?;
            ensure!(
                row.contains("not resolvable"),
                "a few minutes of a quiet simulated field cannot resolve a ratio: {row:?}"
            );
            let loaded = text_of(&c, "#before .source .loaded", 5).await?;
            ensure!(
                loaded.contains(&name) && loaded.contains("1s"),
                "{loaded:?}"
            );
            check_layout(&c).await?;
            full_page_screenshot(&c, TEST, "recording").await?;
            Ok(())
        })
        .await;
}
