//! A whole calibration driven only through the browser (issue 9): the operator clicks the
//! wizard's buttons and moves the simulated sensor with the simulator panel; a colleague logged
//! in as an observer follows every step in a second browser, without a single command button.
//! Along the way: a reload in the middle of a measurement comes back to the same step with its
//! progress bar, and the Italian switch turns the page's words. At the end the simulated
//! instrument holds its truth within 5 ppm (K1) and 20 ppm (K2).
//!
//! A screenshot of every kind of step is kept in `target/test-artifacts/browser_calibration/`.

use std::collections::HashSet;
use std::time::{Duration, Instant};

use anyhow::{Context, bail, ensure};
use fantoccini::{Client, Locator};
use serde_json::Value;
use taratura_tests::artifacts_dir;
use taratura_tests::browser::Browser;
use taratura_tests::client::ApiClient;
use taratura_tests::pages::{log_in, until};
use taratura_tests::server::TaraturaServer;

use crate::calibration_support;

use calibration_support::{check_against_truth, truth_file};

const ARTIFACTS: &str = "browser_calibration";
/// How long a page may take to show something (wall time, generous for two busy cores).
const PAGE: Duration = Duration::from_secs(30);
/// How long one action may keep the session busy.
const ACTION: Duration = Duration::from_secs(240);

/// What the wizard shows, read in one script.
#[derive(Debug, Clone, PartialEq)]
struct Shown {
    step: Option<String>,
    axis: Option<String>,
    position: Option<String>,
    busy: bool,
    progress: bool,
    errors: Vec<String>,
    last_error: Option<String>,
    title: String,
}

impl Shown {
    fn key(&self) -> (Option<String>, Option<String>, Option<String>) {
        (self.step.clone(), self.axis.clone(), self.position.clone())
    }

    fn all_errors(&self) -> String {
        let mut all = self.errors.join(" | ");
        if let Some(last) = &self.last_error {
            all.push_str(" | ");
            all.push_str(last);
        }
        all
    }
}

async fn shown(c: &Client) -> anyhow::Result<Shown> {
    let v = c
        .execute(
            "const t = document.querySelector('#step-title');\
             const w = document.querySelector('#wizard');\
             const last = document.querySelector('#last-error');\
             return {\
               step: t ? t.dataset.step : null,\
               axis: t && t.dataset.axis ? t.dataset.axis : null,\
               position: t && t.dataset.position ? t.dataset.position : null,\
               title: t ? t.textContent : '',\
               busy: w ? w.dataset.busy === 'true' : false,\
               progress: !!document.querySelector('#busy-progress'),\
               errors: [...document.querySelectorAll('.action-error')].map(e => e.textContent),\
               last: last ? last.textContent : null };",
            vec![],
        )
        .await?;
    let text = |k: &str| v[k].as_str().map(str::to_string);
    Ok(Shown {
        step: text("step"),
        axis: text("axis"),
        position: text("position"),
        busy: v["busy"].as_bool().unwrap_or(false),
        progress: v["progress"].as_bool().unwrap_or(false),
        errors: v["errors"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|e| e.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default(),
        last_error: text("last"),
        title: text("title").unwrap_or_default(),
    })
}

/// Waits until the session has been idle for two looks 300 ms apart (a finished action may be
/// followed at once by the next step's preparation).
async fn idle(c: &Client) -> anyhow::Result<Shown> {
    let start = Instant::now();
    let mut calm = 0;
    loop {
        let s = shown(c).await?;
        if s.busy || s.step.is_none() {
            calm = 0;
        } else {
            calm += 1;
            if calm >= 2 {
                return Ok(s);
            }
        }
        if start.elapsed() > ACTION {
            bail!("the session stayed busy for over {ACTION:?}: {s:?}");
        }
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
}

async fn shot(c: &Client, name: &str) {
    if let Ok(png) = c.screenshot().await {
        let _ = std::fs::write(artifacts_dir(ARTIFACTS).join(format!("{name}.png")), png);
    }
}

async fn click(c: &Client, css: &str) -> anyhow::Result<()> {
    c.wait()
        .at_most(PAGE)
        .for_element(Locator::Css(css))
        .await
        .with_context(|| format!("no {css}"))?
        .click()
        .await
        .with_context(|| format!("click {css}"))?;
    Ok(())
}

/// Clicks an action button once the session is idle and the button enabled, then waits until
/// the action has been answered and finished. Returns what the page shows then.
async fn act(c: &Client, action: &str) -> anyhow::Result<Shown> {
    let css = format!("button[data-action='{action}']");
    idle(c).await?;
    until(&format!("{css} enabled"), PAGE, || async {
        Ok(match c.find(Locator::Css(&css)).await {
            Ok(button) => button.is_enabled().await?.then_some(()),
            Err(_) => None,
        })
    })
    .await?;
    let before = shown(c).await?;
    click(c, &css).await?;
    // Accepted when the page is busy, at another step, or shows an error.
    let _ = until(
        &format!("an answer to {action}"),
        Duration::from_secs(20),
        || async {
            let s = shown(c).await?;
            Ok((s.busy || s.key() != before.key() || !s.errors.is_empty()).then_some(()))
        },
    )
    .await;
    idle(c).await
}

/// Moves the simulated sensor with the simulator panel.
async fn mount(c: &Client, preset: &str) -> anyhow::Result<()> {
    click(
        c,
        &format!("#simulator-panel button[data-preset='{preset}']"),
    )
    .await?;
    until(&format!("the simulator to take {preset}"), PAGE, || async {
        Ok(match c.find(Locator::Id("sim-message")).await {
            Ok(m) => {
                let class = m.attr("class").await?.unwrap_or_default();
                ensure!(
                    !class.contains("bad"),
                    "simulator refused {preset}: {}",
                    m.text().await?
                );
                Some(())
            }
            Err(_) => None,
        })
    })
    .await
}

/// Mounts the sensor as asked and confirms, again if the hand was too far off.
async fn mount_and_confirm(c: &Client, preset: &str) -> anyhow::Result<()> {
    let mut reasons = Vec::new();
    for _ in 0..8 {
        mount(c, preset).await?;
        let before = shown(c).await?;
        let after = act(c, "confirm").await?;
        if after.key() != before.key() {
            return Ok(());
        }
        reasons.push(after.all_errors());
    }
    bail!("could not mount {preset} within the tolerance: {reasons:#?}")
}

/// Null, then record, until the record is accepted.
async fn null_and_record(c: &Client) -> anyhow::Result<()> {
    let mut reasons = Vec::new();
    // One DAC code moves the axis by K1 ≈ 2.2 nT: with the field half-way between two codes
    // no code is within ±1 nT until the field drifts; wait a little between later tries.
    for attempt in 0..30 {
        if attempt >= 6 {
            tokio::time::sleep(Duration::from_millis(500)).await;
        }
        let before = shown(c).await?;
        let after = act(c, "null").await?;
        ensure!(
            after.errors.is_empty() && after.last_error.is_none(),
            "null failed: {}",
            after.all_errors()
        );
        let after = act(c, "record").await?;
        if after.key() != before.key() {
            return Ok(());
        }
        let why = after.all_errors();
        ensure!(why.contains("within ±"), "record failed: {why}");
        reasons.push(why);
    }
    bail!("the axis did not null: {reasons:#?}")
}

/// Whether the observer shows the operator's step within a second, without command buttons.
async fn observer_follows(obs: &Client, expected: &Shown) -> anyhow::Result<()> {
    let seen = until(
        "the observer to show the same step",
        Duration::from_secs(1),
        || async {
            let s = shown(obs).await?;
            Ok((s.key() == expected.key()).then_some(s))
        },
    )
    .await
    .with_context(|| {
        format!(
            "the observer did not follow to {:?} within a second",
            expected.key()
        )
    })?;
    let buttons = obs
        .execute(
            "return document.querySelectorAll('button[data-action], button[data-preset], \
             button[data-tilt], button[data-sim], #take-control, #simulator-panel').length;",
            vec![],
        )
        .await?
        .as_u64()
        .unwrap_or(u64::MAX);
    ensure!(
        buttons == 0,
        "the observer sees {buttons} command buttons at {:?}",
        seen.key()
    );
    Ok(())
}

/// Runs the whole calibration from the start form to the done screen.
async fn calibrate(c: &Client, obs: &Client, api: &ApiClient) -> anyhow::Result<()> {
    // Take control in the top bar, then start from the form.
    click(c, "#take-control").await?;
    until("control to be ours", PAGE, || async {
        let text = c.find(Locator::Id("control-holder")).await?.text().await?;
        Ok(text.contains("admin").then_some(()))
    })
    .await?;
    c.wait()
        .at_most(PAGE)
        .for_element(Locator::Id("start-form"))
        .await
        .context("no start form")?;
    shot(c, "00-start-form").await;
    c.find(Locator::Id("start-note"))
        .await?
        .send_keys("browser calibration")
        .await?;
    c.find(Locator::Id("start-delta-f"))
        .await?
        .send_keys("3")
        .await?;
    c.find(Locator::Id("start-delta-f-u"))
        .await?
        .send_keys("0.1")
        .await?;
    click(c, "#start-calibration").await?;
    until("the wizard", PAGE, || async {
        let s = shown(c).await?;
        Ok((s.step.as_deref().is_some_and(|s| s != "none")).then_some(()))
    })
    .await?;

    let mut seen_kinds: HashSet<String> = HashSet::new();
    let mut reloaded = false;
    let mut steps = 0;
    loop {
        let s = idle(c).await?;
        observer_follows(obs, &s).await?;
        let step = s.step.clone().unwrap_or_default();
        if seen_kinds.insert(step.clone()) {
            shot(c, &format!("{:02}-{step}", seen_kinds.len())).await;
            shot(obs, &format!("observer-{step}")).await;
        }
        steps += 1;
        ensure!(steps < 200, "too many steps: {s:?}");
        let axis = s.axis.clone().unwrap_or_default();
        let position = s.position.clone().unwrap_or_default();
        match step.as_str() {
            "field_stability" | "reference_field" | "k2_baseline" => {
                let after = act(c, "record").await?;
                ensure!(
                    after.key() != s.key(),
                    "record at {step} failed: {}",
                    after.all_errors()
                );
            }
            "k2_measure" if !reloaded => {
                // Reload in the middle of the measurement: the page comes back to the same
                // step with its progress bar.
                idle(c).await?;
                click(c, "button[data-action='record']").await?;
                until("the measurement to run", PAGE, || async {
                    let s = shown(c).await?;
                    Ok(s.progress.then_some(()))
                })
                .await?;
                shot(c, "busy-k2_measure").await;
                c.refresh().await?;
                let back = until(
                    "the reloaded page at the same step with progress",
                    PAGE,
                    || async {
                        let now = shown(c).await?;
                        Ok((now.key() == s.key() && now.progress).then_some(now))
                    },
                )
                .await?;
                shot(c, "reloaded-k2_measure").await;
                ensure!(back.busy, "after the reload the step is not busy: {back:?}");
                reloaded = true;
                let after = idle(c).await?;
                ensure!(
                    after.key() != s.key(),
                    "record at {step} failed: {}",
                    after.all_errors()
                );
            }
            "k2_measure" => {
                let after = act(c, "record").await?;
                ensure!(
                    after.key() != s.key(),
                    "record at {step} failed: {}",
                    after.all_errors()
                );
            }
            "align" => mount_and_confirm(c, &format!("{axis}_{position}")).await?,
            "null" => null_and_record(c).await?,
            "write_k1" | "write_k2" => {
                idle(c).await?;
                click(c, "button[data-action='write']").await?;
                c.wait()
                    .at_most(PAGE)
                    .for_element(Locator::Css("#write-dialog #write-diff tbody tr"))
                    .await
                    .context("no write dialog with the changes")?;
                if seen_kinds.insert(format!("{step}-dialog")) {
                    shot(c, &format!("dialog-{step}")).await;
                }
                click(c, "#write-dialog .dialog-confirm").await?;
                until("the write to start", Duration::from_secs(20), || async {
                    let now = shown(c).await?;
                    Ok((now.busy || now.key() != s.key() || !now.errors.is_empty()).then_some(()))
                })
                .await?;
                let after = idle(c).await?;
                ensure!(
                    after.key() != s.key(),
                    "write failed: {}",
                    after.all_errors()
                );
            }
            "k2_orient" => mount_and_confirm(c, "meridian").await?,
            "comparison" => {
                let after = act(c, "skip").await?;
                ensure!(
                    after.key() != s.key(),
                    "skip failed: {}",
                    after.all_errors()
                );
            }
            "done" => break,
            other => bail!("unexpected step {other}: {s:?}"),
        }
    }
    ensure!(reloaded, "no K2 measurement to reload during");
    // The K2 plots are drawn.
    let painted: bool = c
        .execute(
            "const c = document.querySelector('#k2-plot-x');\
             if (!c) return false;\
             const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;\
             for (let i = 0; i < d.length; i += 4) { if (d[i] > 150 && d[i+1] < 80 && d[i+3] > 0) return true; }\
             return false;",
            vec![],
        )
        .await?
        .as_bool()
        .unwrap_or(false);
    ensure!(painted, "the X three-point plot has no red points");
    shot(c, "done-results").await;

    // Italian: the Calibrate page's strings switch with the language select.
    let english = shown(c).await?.title;
    c.find(Locator::Id("language"))
        .await?
        .select_by_value("it")
        .await?;
    let italian = until("the Italian title", PAGE, || async {
        let s = shown(c).await?;
        Ok((s.title != english).then_some(s.title))
    })
    .await?;
    ensure!(
        italian == "Taratura completata",
        "Italian title {italian:?}"
    );
    let summary = c
        .find(Locator::Css("#k1-results summary"))
        .await?
        .text()
        .await?;
    ensure!(
        summary.contains("Parte 1"),
        "K1 results heading in Italian: {summary:?}"
    );
    shot(c, "done-italian").await;

    // Remembered: a reload comes back in Italian, its texts fetched before the first view (the
    // pages' names are never raw keys or English on the way). The finished session has been
    // closed, so the page comes back to the start form.
    c.refresh().await?;
    let navs = std::cell::RefCell::new(Vec::new());
    let seen = &navs;
    until(
        "the Italian pages' names after a reload",
        PAGE,
        || async move {
            let nav = c
                .execute(
                    "const n = document.querySelector('nav.pages'); return n ? n.innerText : '';",
                    vec![],
                )
                .await?;
            let nav = nav.as_str().unwrap_or_default().to_string();
            if nav.trim().is_empty() {
                return Ok(None);
            }
            seen.borrow_mut().push(nav.clone());
            Ok(nav.contains("In diretta").then_some(()))
        },
    )
    .await?;
    let navs = navs.into_inner();
    ensure!(
        navs.iter()
            .all(|n| n.contains("In diretta") && n.contains("Storico") && !n.contains("nav.")),
        "the pages' names shown while reloading: {navs:?}"
    );
    let lang = c
        .execute("return document.documentElement.lang;", vec![])
        .await?;
    ensure!(
        lang == "it",
        "the page's lang attribute after a reload: {lang}"
    );

    // The instrument holds its truth.
    let (_, list) = api.get("/api/calibrations").await;
    let id = list[0]["id"].as_i64().context("a session id")?;
    let (_, view) = api.get(&format!("/api/calibrations/{id}")).await;
    ensure!(view["status"] == "done", "status {}", view["status"]);
    let figures = check_against_truth(api, &view).await;
    eprintln!("browser calibration: {steps} steps\n{figures}");
    Ok(())
}

#[tokio::test]
async fn a_whole_calibration_through_the_browser_with_an_observer_following() {
    let dir = tempfile::tempdir().expect("temp dir");
    let truth = truth_file(dir.path(), 3.0, 3.0, 40.0);
    let server = TaraturaServer::simulated(40.0, &["--sim-truth", &truth]).await;
    server.add_user("olga", "observer", "olga-password");
    let api = server.admin().await;
    api.wait_status(PAGE, "streaming with coefficients", |s: &Value| {
        s["recording"] == true && !s["coefficients"].is_null()
    })
    .await;
    let operator = Browser::start(ARTIFACTS).await;
    let observer = Browser::start("browser_calibration_observer").await;
    // The operator on a tablet in portrait, the colleague at a desk; tall windows, so that the
    // screenshots show the whole page.
    let _ = operator.client.set_window_size(820, 2200).await;
    let _ = observer.client.set_window_size(1280, 2600).await;
    let obs = observer.client.clone();
    let url = server.url("/calibrate");
    let admin_password = server.admin_password.clone();
    operator
        .check(|c| async move {
            log_in(&obs, &url, "olga", "olga-password").await?;
            log_in(&c, &url, "admin", &admin_password).await?;
            let outcome = calibrate(&c, &obs, &api).await;
            if outcome.is_err() {
                shot(&obs, "observer-failure").await;
            }
            outcome
        })
        .await;
    observer.close().await;
}
