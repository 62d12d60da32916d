//! Coefficient writes through the real binary to the simulated instrument: the firmware's
//! stop → write → read back → start, the backup taken first, the 1 % rule, the audit trail.

use std::time::Duration;

use serde_json::{Value, json};
use taratura_tests::client::ApiClient;
use taratura_tests::server::TaraturaServer;

const WAIT: Duration = Duration::from_secs(20);

async fn ready(admin: &ApiClient) -> Value {
    let status = admin
        .wait_status(WAIT, "recording with coefficients known", |s| {
            s["recording"] == true && !s["coefficients"].is_null()
        })
        .await;
    let (code, _) = admin.post("/api/control/take", json!({})).await;
    assert_eq!(code, 200);
    status
}

fn f32_of(v: &Value) -> f32 {
    v.as_f64().expect("number") as f32
}

#[tokio::test]
async fn a_write_goes_through_stop_and_start_keeps_a_backup_and_reads_back_equal() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    ready(&admin).await;
    let read = admin.command(json!({"command": "read_coefficients"})).await;
    let old = read["coefficients"].clone();
    let mut new = old.clone();
    // A K2 correction of +0.03 %, as part 2 of the procedure produces.
    new["K2x"] = json!(old["K2x"].as_f64().expect("K2x") * 1.0003);
    let (_, before) = admin.get("/api/simulator/state").await;
    let commands_before = before["recent_commands"].as_array().expect("list").len();

    let outcome = admin
        .command(json!({"command": "write_coefficients", "coefficients": new}))
        .await;
    assert_eq!(outcome["outcome"], "coefficients_written");
    // Read back equal to what was asked, as float32 (what the instrument stores).
    for key in ["K1x", "K2x", "K2y", "K2z", "KVBAT"] {
        assert_eq!(
            f32_of(&outcome["read_back"][key]),
            f32_of(&new[key]),
            "{key}"
        );
    }
    let changes = outcome["changes"].as_array().expect("changes");
    assert_eq!(changes.len(), 1, "only K2x changed: {changes:?}");
    assert_eq!(changes[0]["key"], "K2x");

    // The instrument now holds the new set.
    let (_, after) = admin.get("/api/simulator/state").await;
    assert_eq!(
        f32_of(&after["stored_coefficients"]["K2x"]),
        f32_of(&new["K2x"])
    );
    // One stop: the check that the instrument still holds the backed-up set, the write, the
    // read-back, then start — in that order, each while stopped.
    let sent: Vec<String> = after["recent_commands"].as_array().expect("list")[commands_before..]
        .iter()
        .map(|c| {
            let name = c["command"].as_str().unwrap_or_default();
            name.split('(').next().unwrap_or_default().to_string()
        })
        .collect();
    assert_eq!(
        sent,
        [
            "StopAcquisition",
            "ReadCoefficients2",
            "SetCoefficients2",
            "ReadCoefficients2",
            "StartAcquisition",
        ],
        "commands the instrument received"
    );
    // Acquisition runs again and frames resume.
    admin
        .wait_status(WAIT, "recording again", |s| s["recording"] == true)
        .await;
    let mut live = admin.live().await;
    assert!(live.next_frame(WAIT).await.is_some());

    // The backup is the set that was in the instrument before the write.
    let backup_id = outcome["backup_id"].as_i64().expect("backup id");
    let (code, backup) = admin
        .get(&format!("/api/coefficients/snapshots/{backup_id}"))
        .await;
    assert_eq!(code, 200, "{backup}");
    assert_eq!(f32_of(&backup["coefficients"]["K2x"]), f32_of(&old["K2x"]));
    assert!(backup["def_text"].as_str().expect(".def").contains("K2x="));
    assert_eq!(backup["user"], "admin");

    // And the audit trail names who did what.
    let (_, audit) = admin.get("/api/audit").await;
    let entry = audit
        .as_array()
        .expect("list")
        .iter()
        .find(|e| e["command"] == "write_coefficients")
        .expect("audited");
    assert_eq!(entry["user"], "admin");
    assert_eq!(entry["ok"], true);
}

#[tokio::test]
async fn large_changes_implausible_values_and_bad_requests_are_refused_and_audited() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    let admin = server.admin().await;
    ready(&admin).await;
    let read = admin.command(json!({"command": "read_coefficients"})).await;
    let old = read["coefficients"].clone();

    let mut big = old.clone();
    big["K1x"] = json!(old["K1x"].as_f64().expect("K1x") * 1.02);
    let (code, answer) = admin
        .post(
            "/api/instrument/commands",
            json!({"command": "write_coefficients", "coefficients": big}),
        )
        .await;
    assert_eq!(code, 400, "{answer}");
    let message = answer["error"].as_str().expect("message");
    assert!(
        message.contains("K1x") && message.contains("1 %"),
        "{message}"
    );
    let (_, state) = admin.get("/api/simulator/state").await;
    assert_eq!(
        f32_of(&state["stored_coefficients"]["K1x"]),
        f32_of(&old["K1x"]),
        "nothing written"
    );

    // Confirmed explicitly, it goes through.
    let outcome = admin
        .command(json!({"command": "write_coefficients", "coefficients": big, "allow_large_change": true}))
        .await;
    assert_eq!(f32_of(&outcome["read_back"]["K1x"]), f32_of(&big["K1x"]));

    let mut absurd = old.clone();
    absurd["K2y"] = json!(1.0);
    let (code, answer) = admin
        .post(
            "/api/instrument/commands",
            json!({"command": "write_coefficients", "coefficients": absurd}),
        )
        .await;
    assert_eq!(code, 400);
    assert!(
        answer["error"].as_str().expect("message").contains("K2y"),
        "{answer}"
    );

    let (code, answer) = admin
        .post(
            "/api/instrument/commands",
            json!({"command": "set_dac", "axis": "x", "code": 40000}),
        )
        .await;
    assert_eq!(code, 400);
    assert!(
        answer["error"].as_str().expect("message").contains("32767"),
        "{answer}"
    );

    let response = admin
        .http
        .post(server.url("/api/instrument/commands"))
        .header("content-type", "application/json")
        .body("{\"command\": \"set_dac\", \"axis\": ")
        .send()
        .await
        .expect("POST");
    assert_eq!(response.status(), 400);

    let (_, audit) = admin.get("/api/audit").await;
    let entries = audit.as_array().expect("list");
    let writes: Vec<&Value> = entries
        .iter()
        .filter(|e| e["command"] == "write_coefficients")
        .collect();
    assert_eq!(writes.len(), 3, "{writes:?}");
    assert_eq!(writes.iter().filter(|e| e["ok"] == true).count(), 1);
    assert!(
        entries
            .iter()
            .any(|e| e["command"] == "set_dac" && e["ok"] == false)
    );
    // The body that was not JSON is there too, with the parser's reason.
    let invalid = entries
        .iter()
        .find(|e| e["command"] == "invalid request")
        .expect("the malformed request is audited");
    assert_eq!(invalid["ok"], false);
    assert_eq!(invalid["user"], "admin");
    assert!(
        invalid["outcome"]
            .as_str()
            .expect("outcome")
            .contains("invalid request body"),
        "{invalid}"
    );
}

#[tokio::test]
async fn commands_need_control_and_a_second_operator_is_told_who_has_it() {
    let server = TaraturaServer::simulated(10.0, &[]).await;
    server.add_user("bruno", "operator", "bruno-password");
    let admin = server.admin().await;
    ready(&admin).await;
    let bruno = ApiClient::login(&server.base_url, "bruno", "bruno-password").await;
    let (code, answer) = bruno
        .post(
            "/api/instrument/commands",
            json!({"command": "set_dac", "axis": "x", "code": 0}),
        )
        .await;
    assert_eq!(code, 409, "{answer}");
    assert!(
        answer["error"].as_str().expect("message").contains("admin"),
        "{answer}"
    );
    // Everyone sees who holds control, in the status.
    let status = bruno.status().await;
    assert_eq!(status["controller"], "admin");
}
