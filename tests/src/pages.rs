//! Steps the page tests share: logging in through the form, pictures at the sizes operators
//! use, and checking that a canvas has been painted.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, ensure};
use fantoccini::{Client, Locator};

use crate::artifacts_dir;

/// A laptop on the bench beside the instrument.
pub const LAPTOP: (u32, u32) = (1280, 800);
/// A tablet carried around the pillar.
pub const TABLET: (u32, u32) = (820, 1180);

/// Opens `url`, logs in through the top bar's form and waits until the user bar shows `name`.
pub async fn log_in(c: &Client, url: &str, name: &str, password: &str) -> anyhow::Result<()> {
    c.goto(url).await?;
    let form = c
        .wait()
        .at_most(Duration::from_secs(20))
        .for_element(Locator::Css("form#login"))
        .await
        .context("no login form")?;
    form.find(Locator::Css("input[name='name']"))
        .await?
        .send_keys(name)
        .await?;
    form.find(Locator::Css("input[name='password']"))
        .await?
        .send_keys(password)
        .await?;
    form.find(Locator::Css("button[type='submit']"))
        .await?
        .click()
        .await?;
    let user = c
        .wait()
        .at_most(Duration::from_secs(20))
        .for_element(Locator::Id("current-user"))
        .await
        .context("not logged in after the form")?
        .text()
        .await?;
    ensure!(user.contains(name), "user bar {user:?}");
    Ok(())
}

/// Resizes the window so that the page's viewport is `size` (headless Chromium's window has no
/// frame, but the difference is measured rather than assumed).
pub async fn set_viewport(c: &Client, size: (u32, u32)) -> anyhow::Result<()> {
    c.set_window_size(size.0, size.1).await?;
    let inner = c
        .execute("return [window.innerWidth, window.innerHeight];", vec![])
        .await?;
    let (w, h) = (
        inner[0].as_u64().unwrap_or(0) as u32,
        inner[1].as_u64().unwrap_or(0) as u32,
    );
    if (w, h) != size && w > 0 && h > 0 {
        c.set_window_size(
            size.0 + (size.0 - w.min(size.0)),
            size.1 + (size.1 - h.min(size.1)),
        )
        .await?;
    }
    // Let the plots redraw at the new width.
    tokio::time::sleep(Duration::from_millis(600)).await;
    Ok(())
}

/// Saves a screenshot of the viewport as `target/test-artifacts/<test>/<name>.png`, always
/// (these pictures are looked at, not only on failure).
pub async fn screenshot(c: &Client, test: &str, name: &str) -> anyhow::Result<PathBuf> {
    let png = c.screenshot().await?;
    let path = artifacts_dir(test).join(format!("{name}.png"));
    std::fs::write(&path, png)?;
    Ok(path)
}

/// Saves a picture of the whole page (beyond the viewport) through the DevTools protocol.
pub async fn full_page_screenshot(c: &Client, test: &str, name: &str) -> anyhow::Result<PathBuf> {
    let height = c
        .execute(
            "return Math.ceil(document.documentElement.scrollHeight);",
            vec![],
        )
        .await?
        .as_u64()
        .unwrap_or(800) as u32;
    let width = c
        .execute("return window.innerWidth;", vec![])
        .await?
        .as_u64()
        .unwrap_or(1280) as u32;
    let (old_w, old_h) = {
        let r = c.get_window_size().await?;
        (r.0 as u32, r.1 as u32)
    };
    c.set_window_size(width + (old_w.saturating_sub(width)), height.max(200) + 100)
        .await?;
    tokio::time::sleep(Duration::from_millis(600)).await;
    let path = screenshot(c, test, name).await;
    c.set_window_size(old_w, old_h).await?;
    path
}

/// Whether the canvas matching `selector` has pixels of the given colour family painted (not
/// only the white background, axes and grid): `min_pixels` pixels whose colour is within 40 of
/// `rgb` on each channel.
pub async fn canvas_has_colour(
    c: &Client,
    selector: &str,
    rgb: (u8, u8, u8),
    min_pixels: u32,
) -> anyhow::Result<bool> {
    let script = format!(
        "const c = document.querySelector({selector:?}); if (!c) return -1;\
         const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;\
         let n = 0;\
         for (let i = 0; i < d.length; i += 4) {{\
           if (Math.abs(d[i] - {r}) < 40 && Math.abs(d[i+1] - {g}) < 40 && Math.abs(d[i+2] - {b}) < 40 && d[i+3] > 0) n++;\
         }}\
         return n;",
        r = rgb.0,
        g = rgb.1,
        b = rgb.2
    );
    let n = c.execute(&script, vec![]).await?.as_i64().unwrap_or(-1);
    Ok(n >= i64::from(min_pixels))
}

/// No element of the page sticks out of its box (clipped or overlapping numbers): every table
/// cell's content fits its cell, and the page does not scroll sideways.
pub async fn check_layout(c: &Client) -> anyhow::Result<()> {
    let report = c
        .execute(
            "const bad = [];\
             document.querySelectorAll('td, th').forEach(e => {\
               if (e.scrollWidth > e.clientWidth + 1) bad.push(e.textContent.slice(0, 40));\
             });\
             if (document.documentElement.scrollWidth > window.innerWidth + 1) bad.push('page scrolls sideways');\
             return bad;",
            vec![],
        )
        .await?;
    let bad = report.as_array().cloned().unwrap_or_default();
    ensure!(bad.is_empty(), "clipped: {bad:?}");
    Ok(())
}

/// No table is wider than the page or than the box that holds it: every number of every row
/// is in view without scrolling sideways (on a tablet, a table that scrolls hides the columns
/// with the buttons).
pub async fn check_tables_fit(c: &Client) -> anyhow::Result<()> {
    let report = c
        .execute(
            "const bad = [];\
             const page = document.body.getBoundingClientRect().right;\
             document.querySelectorAll('table').forEach(t => {\
               const r = t.getBoundingClientRect();\
               const box = t.parentElement ? t.parentElement.getBoundingClientRect().right : page;\
               if (r.width > 0 && (r.right > page + 1 || r.right > box + 1))\
                 bad.push((t.id || t.className || 'table') + ' ends at ' + Math.round(r.right) + ' px, its box at ' + Math.round(Math.min(page, box)));\
             });\
             return bad;",
            vec![],
        )
        .await?;
    let bad = report.as_array().cloned().unwrap_or_default();
    ensure!(bad.is_empty(), "tables wider than their box: {bad:?}");
    Ok(())
}

/// Polls `check` every 100 ms until it gives a value or `timeout` passes.
pub async fn until<T, F, Fut>(what: &str, timeout: Duration, mut check: F) -> anyhow::Result<T>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = anyhow::Result<Option<T>>>,
{
    let start = std::time::Instant::now();
    loop {
        if let Some(value) = check().await? {
            return Ok(value);
        }
        if start.elapsed() > timeout {
            anyhow::bail!("timed out after {timeout:?} waiting for {what}");
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}
