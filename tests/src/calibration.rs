//! An operator running a whole calibration through the HTTP API only: the session's actions
//! (`/api/calibrations/{id}/actions`) and, as their hands on the sensor mount, the simulator's
//! control API (`/api/simulator/orientation`). What a script at an observatory would do.
//!
//! The scalar calibration's level positions are set as exact rotations (`{"matrix": …}`, body
//! → NED): the hands know the magnetic-meridian mark, so the test takes the site's declination
//! from the simulator's truth to turn the position's magnetic frame into the simulator's
//! geographic one. The session itself never sees the truth.

use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::client::ApiClient;

/// How long one action may stay busy before the test gives up (wall time).
pub const ACTION_TIMEOUT: Duration = Duration::from_secs(240);

/// The operator's side of a session.
pub struct Operator<'a> {
    pub api: &'a ApiClient,
    pub id: i64,
    /// Actions sent, in order (for the closing figures and for failures).
    pub log: Vec<String>,
    /// Presses of Null each null step took before its record was accepted, in order.
    pub null_presses: Vec<usize>,
    /// The site's declination (degrees), read from the simulator's truth when first needed.
    declination_deg: Option<f64>,
}

/// The newest `n` entries of a session's history, newest first: note or event, in a line each.
pub fn latest_entries(view: &Value, n: usize) -> Vec<String> {
    view["events"]
        .as_array()
        .map(|e| {
            e.iter()
                .rev()
                .take(n)
                .map(|e| format!("{} {} {}", e["time"], e["note"], e["event"]["event"]))
                .collect()
        })
        .unwrap_or_default()
}

/// The step's serde tag, e.g. `"null"`.
pub fn step_tag(view: &Value) -> String {
    view["step"]["id"]["step"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

/// The step's axis and position, where it has them.
pub fn step_axis(view: &Value) -> Option<String> {
    view["step"]["id"]["axis"].as_str().map(str::to_string)
}

impl<'a> Operator<'a> {
    /// Takes control and starts a session with `body`; panics unless it answers 201.
    pub async fn start(api: &'a ApiClient, body: Value) -> (Operator<'a>, Value) {
        let (code, answer) = api.post("/api/control/take", json!({})).await;
        assert_eq!(code, 200, "take control: {answer}");
        let (code, view) = api.post("/api/calibrations", body).await;
        assert_eq!(code, 201, "start a calibration: {view}");
        let id = view["id"].as_i64().expect("a session id");
        (
            Operator {
                api,
                id,
                log: Vec::new(),
                null_presses: Vec::new(),
                declination_deg: None,
            },
            view,
        )
    }

    /// An existing session (after a restart).
    pub fn resume(api: &'a ApiClient, id: i64) -> Operator<'a> {
        Operator {
            api,
            id,
            log: Vec::new(),
            null_presses: Vec::new(),
            declination_deg: None,
        }
    }

    pub async fn view(&self) -> Value {
        let (code, view) = self
            .api
            .get(&format!("/api/calibrations/{}", self.id))
            .await;
        assert_eq!(code, 200, "session view: {view}");
        view
    }

    /// Polls until no action is busy; returns the view.
    pub async fn idle(&self) -> Value {
        let start = Instant::now();
        loop {
            let view = self.view().await;
            if view["busy"].is_null() {
                return view;
            }
            assert!(
                start.elapsed() < ACTION_TIMEOUT,
                "session {} busy for over {ACTION_TIMEOUT:?}: {}",
                self.id,
                view["busy"]
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// Sends an action (waiting first for the session to be idle); returns the HTTP code and
    /// the answer.
    pub async fn send(&mut self, action: Value) -> (u16, Value) {
        self.idle().await;
        self.log.push(action.to_string());
        self.api
            .post(&format!("/api/calibrations/{}/actions", self.id), action)
            .await
    }

    /// Sends an action that must be accepted, waits for it, and returns the view; panics with
    /// the session's error otherwise.
    pub async fn must(&mut self, action: Value) -> Value {
        let (code, answer) = self.send(action.clone()).await;
        assert!(
            code == 200 || code == 202,
            "{action} refused with {code}: {answer}"
        );
        let view = self.idle().await;
        assert!(
            view["last_error"].is_null(),
            "{action} failed: {}; latest entries {:#?}",
            view["last_error"],
            latest_entries(&view, 12)
        );
        view
    }

    /// Mounts the sensor as the step asks (the simulator's presets, set by hand with its hand
    /// error), then confirms; re-mounts when the hand was too far off (transverse > 100 nT).
    pub async fn mount_and_confirm(&mut self, preset: &str) -> Value {
        let mut reasons = Vec::new();
        for _ in 0..8 {
            let (code, answer) = self
                .api
                .post("/api/simulator/orientation", json!({ "preset": preset }))
                .await;
            assert_eq!(code, 200, "set the sensor to {preset}: {answer}");
            let (code, answer) = self.send(json!({"action": "confirm"})).await;
            if code == 200 || code == 202 {
                let view = self.idle().await;
                if view["last_error"].is_null() {
                    return view;
                }
                reasons.push(view["last_error"].to_string());
            } else {
                assert_eq!(code, 409, "confirm: {answer}");
                let message = answer["error"].as_str().unwrap_or_default();
                assert!(message.contains("transverse"), "confirm refused: {message}");
                reasons.push(message.to_string());
            }
        }
        panic!("could not mount the sensor {preset} within ±100 nT in 8 tries: {reasons:#?}");
    }

    /// Presses Null, then records; presses again only when the record is refused for the
    /// ±1 nT null (the server steps until the axis is within it, but with the field half-way
    /// between two codes no code is, until the field drifts). The presses are counted in
    /// [`Operator::null_presses`].
    pub async fn null_and_record(&mut self) -> Value {
        for press in 1..=30 {
            // One DAC code moves the axis by K1 ≈ 2.2 nT: as an operator at the pillar would,
            // wait a little between later tries for the field to drift.
            if press > 6 {
                tokio::time::sleep(Duration::from_millis(500)).await;
            }
            self.must(json!({"action": "null"})).await;
            let (code, answer) = self.send(json!({"action": "record"})).await;
            if code == 409 {
                continue;
            }
            assert_eq!(code, 202, "record: {answer}");
            let view = self.idle().await;
            match view["last_error"].as_str() {
                None => {
                    self.null_presses.push(press);
                    return view;
                }
                Some(e) if e.contains("within ±") => continue,
                Some(e) => panic!("record failed: {e}"),
            }
        }
        let view = self.view().await;
        let notes = latest_entries(&view, 12);
        panic!(
            "the axis did not null within ±1 nT in 30 presses; last error {}, checks {}, latest entries {notes:#?}",
            view["last_error"], view["checks"]
        );
    }

    /// Sets the sensor exactly in the level position the step names.
    pub async fn set_level_position(&mut self, view: &Value) {
        let position: taratura_shared::vector::LevelPosition =
            serde_json::from_value(view["step"]["vector_position"].clone())
                .unwrap_or_else(|e| panic!("a level position in {}: {e}", view["step"]));
        let declination = match self.declination_deg {
            Some(d) => d,
            None => {
                let (code, truth) = self.api.get("/api/simulator/truth").await;
                assert_eq!(code, 200, "simulator truth: {truth}");
                let d = truth["site"]["declination_deg"]
                    .as_f64()
                    .expect("the site's declination");
                self.declination_deg = Some(d);
                d
            }
        };
        let matrix = position.body_to_ned(declination);
        let (code, answer) = self
            .api
            .post("/api/simulator/orientation", json!({ "matrix": matrix }))
            .await;
        assert_eq!(
            code,
            200,
            "set the sensor {}: {answer}",
            position.description()
        );
    }

    /// Runs every step from wherever the session is until it is done (part 3 skipped).
    pub async fn run_to_end(&mut self) -> Value {
        self.run_until(|_| false).await
    }

    /// Runs steps until `stop(view)` holds before a step (or the session ends); returns the
    /// view at that point.
    pub async fn run_until(&mut self, stop: impl Fn(&Value) -> bool) -> Value {
        loop {
            let view = self.idle().await;
            if view["status"] != "active" || stop(&view) {
                return view;
            }
            self.do_step(&view).await;
        }
    }

    /// Does what the current step asks, as an operator would.
    pub async fn do_step(&mut self, view: &Value) {
        let step = step_tag(view);
        match step.as_str() {
            "field_stability" | "reference_field" | "k2_baseline" | "k2_measure" => {
                self.must(json!({"action": "record"})).await;
            }
            "align" => {
                let axis = step_axis(view).expect("an axis");
                let position = view["step"]["id"]["position"].as_str().unwrap_or_default();
                self.mount_and_confirm(&format!("{axis}_{position}")).await;
            }
            "null" => {
                self.null_and_record().await;
            }
            "write_k1" | "write_k2" => {
                self.must(json!({"action": "write"})).await;
            }
            "k2_orient" => {
                self.mount_and_confirm("meridian").await;
            }
            "vector_position" => {
                self.set_level_position(view).await;
                self.must(json!({"action": "record"})).await;
            }
            "comparison" => {
                self.must(json!({"action": "skip"})).await;
            }
            other => panic!("unexpected step {other}: {}", view["step"]),
        }
    }
}
