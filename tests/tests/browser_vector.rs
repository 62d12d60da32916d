//! The scalar calibration in the browser (issue 12, item 3): the start form's opt-in, then —
//! parts 1 and 2 run by the API test operator, the same user — every level position through
//! the wizard: the screen names the position, the simulator panel's hands set it, Record
//! measures it; an observer follows without a button. At the end the results panel shows the
//! nine parameters and that nothing is written, in English and in Italian.
//!
//! Screenshots of each screen are kept in `target/test-artifacts/browser_vector/`.

use std::time::{Duration, Instant};

use anyhow::{Context, bail, ensure};
use fantoccini::{Client, Locator};
use serde_json::{Value, json};
use taratura_tests::artifacts_dir;
use taratura_tests::browser::Browser;
use taratura_tests::calibration::{Operator, step_tag};
use taratura_tests::client::ApiClient;
use taratura_tests::pages::{log_in, until};
use taratura_tests::server::TaraturaServer;

use crate::calibration_support;

use calibration_support::truth_file;

const ARTIFACTS: &str = "browser_vector";
/// How long a page may take to show something (wall time).
const PAGE: Duration = Duration::from_secs(30);
/// How long one position's record may keep the session busy (wall time, at the rate below).
const ACTION: Duration = Duration::from_secs(120);
const RATE: f64 = 50.0;
const POSITIONS: usize = 12;

async fn shot(c: &Client, name: &str) {
    // The step at the top (a click on the simulator panel scrolls the page down to it).
    let _ = c
        .execute(
            "const s = document.querySelector('#step'); if (s) s.scrollIntoView();",
            vec![],
        )
        .await;
    if let Ok(png) = c.screenshot().await {
        let _ = std::fs::write(artifacts_dir(ARTIFACTS).join(format!("{name}.png")), png);
    }
}

/// A screenshot with `css` scrolled to the top.
async fn shot_at(c: &Client, css: &str, name: &str) {
    let script = format!("const e = document.querySelector({css:?}); if (e) e.scrollIntoView();");
    let _ = c.execute(&script, vec![]).await;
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

/// The step the wizard shows, its position number, whether it is busy, and any error.
async fn shown(c: &Client) -> anyhow::Result<Value> {
    Ok(c.execute(
        "const t = document.querySelector('#step-title');\
         const w = document.querySelector('#wizard');\
         const last = document.querySelector('#last-error');\
         return {\
           step: t ? t.dataset.step : null,\
           number: t && t.dataset.position ? t.dataset.position : null,\
           title: t ? t.textContent : '',\
           busy: w ? w.dataset.busy === 'true' : false,\
           errors: [...document.querySelectorAll('.action-error')].map(e => e.textContent),\
           last: last ? last.textContent : null };",
        vec![],
    )
    .await?)
}

/// Sets the named position with the simulator panel and waits for its answer, which names
/// the position (so an earlier answer is not taken for this one).
async fn set_position(c: &Client) -> anyhow::Result<()> {
    let named = c.find(Locator::Id("step-hint")).await?.text().await?;
    click(c, "#simulator-panel button[data-sim='vector-position']").await?;
    until("the simulator to set the position", PAGE, || async {
        Ok(match c.find(Locator::Id("sim-message")).await {
            Ok(m) => {
                let class = m.attr("class").await?.unwrap_or_default();
                let text = m.text().await?;
                ensure!(!class.contains("bad"), "the simulator refused: {text}");
                (text == format!("Done: {named}")).then_some(())
            }
            Err(_) => None,
        })
    })
    .await
}

/// The browser's operator records the current position and waits for the next step.
async fn record(c: &Client, number: &str, shoot_busy: bool) -> anyhow::Result<Value> {
    until("the record button enabled", PAGE, || async {
        let button = c.find(Locator::Css("button[data-action='record']")).await;
        Ok(match button {
            Ok(b) => b.is_enabled().await?.then_some(()),
            Err(_) => None,
        })
    })
    .await?;
    click(c, "button[data-action='record']").await?;
    if shoot_busy {
        until("the measurement to show its progress", PAGE, || async {
            Ok(c.find(Locator::Id("busy-progress"))
                .await
                .is_ok()
                .then_some(()))
        })
        .await?;
        shot(c, "03-busy-vector_position").await;
    }
    until("the next step", ACTION, || async {
        let s = shown(c).await?;
        if let Some(last) = s["last"].as_str() {
            bail!("position {number} failed: {last}");
        }
        let moved = s["step"] != "vector_position" || s["number"].as_str() != Some(number);
        Ok((moved && s["busy"] == false).then_some(s))
    })
    .await
}

/// No command button or simulator control in the observer's page.
async fn no_buttons(obs: &Client) -> anyhow::Result<()> {
    let buttons = obs
        .execute(
            "return document.querySelectorAll('button[data-action], button[data-preset], \
             button[data-tilt], button[data-sim], #take-control, #simulator-panel').length;",
            vec![],
        )
        .await?
        .as_u64()
        .unwrap_or(u64::MAX);
    ensure!(buttons == 0, "the observer sees {buttons} command buttons");
    Ok(())
}

/// Elements wider than their box (clipped or spilling), by selector: none expected.
async fn overflowing(c: &Client) -> anyhow::Result<Vec<String>> {
    let v = c
        .execute(
            "const out = [];\
             for (const el of document.querySelectorAll('#step, #vector-results, #vector-plan, \
                  #simulator-panel, #start-form')) {\
               if (el.scrollWidth > el.clientWidth + 1) out.push(el.id + ' ' + el.scrollWidth + '>' + el.clientWidth);\
               const r = el.getBoundingClientRect();\
               for (const child of el.querySelectorAll('button, p, h2, h3, dl, fieldset')) {\
                 const c = child.getBoundingClientRect();\
                 if (c.width > 0 && (c.right > r.right + 1 || c.left < r.left - 1) && !child.closest('.table-scroll'))\
                   out.push(el.id + ' > ' + child.tagName + '.' + child.className + ' ' + Math.round(c.right) + '>' + Math.round(r.right));\
               }\
             }\
             return out;",
            vec![],
        )
        .await?;
    Ok(v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default())
}

async fn scalar_calibration(
    c: &Client,
    obs: &Client,
    api: &ApiClient,
    url: &str,
) -> anyhow::Result<()> {
    // Take control, tick the scalar calibration and choose 12 positions in the start form.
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
    c.find(Locator::Id("start-storm-check"))
        .await?
        .click()
        .await?;
    c.find(Locator::Id("start-comparison"))
        .await?
        .click()
        .await?;
    c.find(Locator::Id("start-vector")).await?.click().await?;
    c.find(Locator::Id("start-vector-orientations"))
        .await?
        .select_by_value(&POSITIONS.to_string())
        .await?;
    c.find(Locator::Id("start-delta-f"))
        .await?
        .send_keys("3")
        .await?;
    c.find(Locator::Id("start-delta-f-u"))
        .await?
        .send_keys("0.1")
        .await?;
    shot(c, "00-start-form").await;
    let spill = overflowing(c).await?;
    ensure!(spill.is_empty(), "start form: {spill:?}");
    click(c, "#start-calibration").await?;
    until("the wizard", PAGE, || async {
        let s = shown(c).await?;
        Ok((s["step"].as_str().is_some_and(|s| s != "none")).then_some(()))
    })
    .await?;

    // Parts 1 and 2 by the API operator (the same user holds control).
    let (_, list) = api.get("/api/calibrations").await;
    let id = list[0]["id"].as_i64().context("a session id")?;
    let mut op = Operator::resume(api, id);
    let view = op.view().await;
    ensure!(
        view["results"]["vector"]["orientations"] == json!(POSITIONS),
        "the start form's choice: {}",
        view["results"]["vector"]
    );
    let at_vector = op
        .run_until(|view| step_tag(view) == "vector_position")
        .await;
    ensure!(
        at_vector["step"]["id"]["number"] == 1,
        "{}",
        at_vector["step"]
    );

    // Every position through the browser.
    log_in(obs, url, "olga", "olga-password").await?;
    let first = until("the first position on screen", PAGE, || async {
        let s = shown(c).await?;
        Ok((s["step"] == "vector_position" && s["busy"] == false).then_some(s))
    })
    .await?;
    ensure!(first["number"] == "1", "{first}");
    let hint = c.find(Locator::Id("step-hint")).await?.text().await?;
    ensure!(
        hint == "Z down, X towards magnetic north",
        "the position named: {hint:?}"
    );
    let cells = c
        .find_all(Locator::Css("#vector-plan td.plan-cell"))
        .await?
        .len();
    ensure!(cells == POSITIONS, "the plan shows {cells} positions");
    shot(c, "01-vector_position-1").await;
    let spill = overflowing(c).await?;
    ensure!(spill.is_empty(), "position 1: {spill:?}");
    // The observer follows, without a button.
    until("the observer at position 1", PAGE, || async {
        let s = shown(obs).await?;
        Ok((s["step"] == "vector_position" && s["number"] == "1").then_some(()))
    })
    .await?;
    no_buttons(obs).await?;
    shot(obs, "observer-vector_position-1").await;
    // The buttons of the step, and only those.
    let actions: Vec<String> = c
        .execute(
            "return [...document.querySelectorAll('.main-actions button[data-action]')]\
             .map(b => b.dataset.action);",
            vec![],
        )
        .await?
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    ensure!(actions == ["record", "skip"], "buttons {actions:?}");

    let started = Instant::now();
    for number in 1..=POSITIONS {
        let now = shown(c).await?;
        ensure!(
            now["number"] == json!(number.to_string()),
            "expected position {number}: {now}"
        );
        set_position(c).await?;
        if number == 2 {
            shot(c, "02-vector_position-2").await;
            shot_at(c, "#simulator-panel", "02-simulator-panel").await;
            let spill = overflowing(c).await?;
            ensure!(spill.is_empty(), "position 2: {spill:?}");
        }
        record(c, &number.to_string(), number == 3).await?;
    }
    let wall = started.elapsed();
    let done = until("the done screen", PAGE, || async {
        let s = shown(c).await?;
        Ok((s["step"] == "done" && s["busy"] == false).then_some(s))
    })
    .await?;
    ensure!(done["title"] == "Calibration complete", "{done}");

    // The results: nine parameters, the note.
    let rows = c
        .find_all(Locator::Css("#vector-parameters tbody tr"))
        .await?
        .len();
    ensure!(rows == 9, "{rows} parameter rows");
    let def_rows = c
        .find_all(Locator::Css("#vector-def tbody tr"))
        .await?
        .len();
    ensure!(def_rows == 9, "{def_rows} .def rows");
    let note = c
        .find(Locator::Id("vector-results-not-written"))
        .await?
        .text()
        .await?;
    ensure!(
        note.contains("not written until the meaning of the .def's offset and non-orthogonality fields is confirmed on a real LEMI-025"),
        "{note:?}"
    );
    let n = c.find(Locator::Id("vector-n")).await?.text().await?;
    ensure!(n == POSITIONS.to_string(), "n = {n}");
    shot_at(c, "#vector-results", "04-done-vector-results").await;
    let spill = overflowing(c).await?;
    ensure!(spill.is_empty(), "results: {spill:?}");
    no_buttons(obs).await?;
    shot_at(obs, "#vector-results", "observer-done-vector-results").await;

    // Italian.
    c.find(Locator::Id("language"))
        .await?
        .select_by_value("it")
        .await?;
    let italian = until("the Italian results", PAGE, || async {
        let text = c
            .find(Locator::Css("#vector-results summary"))
            .await?
            .text()
            .await?;
        Ok(text.contains("Taratura scalare").then_some(text))
    })
    .await?;
    ensure!(italian.contains("non ortogonalità"), "{italian:?}");
    let note = c
        .find(Locator::Id("vector-results-not-written"))
        .await?
        .text()
        .await?;
    ensure!(note.starts_with("Non scritto nello strumento"), "{note:?}");
    shot_at(c, "#vector-results", "05-done-vector-results-italian").await;

    let (_, view) = api.get(&format!("/api/calibrations/{id}")).await;
    let fit = &view["results"]["vector"]["fit"]["fit"];
    eprintln!(
        "browser scalar calibration: {POSITIONS} positions in {:.1} s wall at rate {RATE}; RMS {} nT, condition {}",
        wall.as_secs_f64(),
        fit["rms_residual_nt"],
        fit["condition_number"]
    );
    Ok(())
}

#[tokio::test]
async fn the_scalar_calibration_through_the_browser_with_an_observer() {
    let dir = tempfile::tempdir().expect("temp dir");
    let truth = truth_file(dir.path(), 3.0, 3.0, 40.0);
    let server = TaraturaServer::simulated(RATE, &["--sim-truth", &truth]).await;
    server.add_user("olga", "observer", "olga-password");
    let api = server.admin().await;
    api.wait_status(PAGE, "streaming with coefficients", |s: &Value| {
        s["recording"] == true && !s["coefficients"].is_null()
    })
    .await;
    let operator = Browser::start(ARTIFACTS).await;
    let observer = Browser::start("browser_vector_observer").await;
    // The operator on a tablet in portrait, the colleague at a desk; tall windows, so that the
    // screenshots show the whole page.
    let _ = operator.client.set_window_size(820, 2200).await;
    let _ = observer.client.set_window_size(1280, 2000).await;
    let obs = observer.client.clone();
    let url = server.url("/calibrate");
    let admin_password = server.admin_password.clone();
    operator
        .check(|c| async move {
            log_in(&c, &url, "admin", &admin_password).await?;
            let outcome = scalar_calibration(&c, &obs, &api, &url).await;
            if outcome.is_err() {
                shot(&obs, "observer-failure").await;
            }
            outcome
        })
        .await;
    observer.close().await;
}
