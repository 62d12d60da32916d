//! Two servers through the real binary: an observatory (simulated instrument) pushing its
//! history to an archive. While the archive is down nothing is lost and, once it is back,
//! everything arrives exactly once; a revoked token is refused and the queue kept; a crash of
//! the observatory with items waiting loses none of them; from another observatory the
//! instrument's history is found through the archive, naming where it came from.

use serde_json::{Value, json};
use taratura_tests::archive::{TokenStore, eventually, token_cli, token_file};
use taratura_tests::calibration::Operator;
use taratura_tests::client::ApiClient;
use taratura_tests::server::TaraturaServer;

async fn archive_sets(archive: &ApiClient, serial: u64) -> Vec<Value> {
    let (_, sets) = archive
        .get(&format!("/api/instruments/{serial}/coefficients"))
        .await;
    sets.as_array().cloned().unwrap_or_default()
}

#[tokio::test]
async fn the_outbox_survives_a_down_archive_a_revoked_token_and_a_crash() {
    let port = taratura_tests::free_port();
    let listen = format!("127.0.0.1:{port}");
    let archive = TaraturaServer::start(&["--archive", "--listen", &listen]).await;
    let issued = token_cli(TokenStore::DataDir(archive.data_dir()), &["add", "LAQ"]);
    assert_eq!(issued["name"], "LAQ");
    let token = issued["token"].as_str().expect("a token").to_string();
    assert_eq!(token.len(), 64);
    let listed = token_cli(TokenStore::DataDir(archive.data_dir()), &["list"]);
    assert_eq!(listed[0]["name"], "LAQ", "{listed}");
    assert!(
        !listed.to_string().contains(&token),
        "the token is shown once only"
    );
    let secrets = tempfile::tempdir().expect("temp dir");
    // Written by hand, with the newline an editor leaves: the server trims it.
    let laq_token = secrets.path().join("archive.token");
    std::fs::write(&laq_token, format!("{token}\n")).expect("token file");

    let url = format!("http://{listen}");
    let observatory = TaraturaServer::simulated(
        40.0,
        &[
            "--observatory",
            "LAQ",
            "--archive-url",
            &url,
            "--archive-token-file",
            laq_token.to_str().expect("UTF-8 path"),
        ],
    )
    .await;
    let laq = observatory.admin().await;
    let central = archive.admin().await;

    // The set read on connecting reaches the archive, with where it came from.
    let found = eventually(60, "the instrument in the archive", async || {
        let (_, list) = central.get("/api/instruments").await;
        list.as_array()
            .is_some_and(|l| !l.is_empty())
            .then_some(list)
    })
    .await;
    assert_eq!(found[0]["observatory"], "LAQ", "{found}");
    let serial = found[0]["serial_number"].as_u64().expect("serial");
    assert_eq!(archive_sets(&central, serial).await.len(), 1);

    // The archive goes down; a .def is imported at the observatory meanwhile.
    let mut archive = archive;
    assert!(archive.terminate().await.success());
    // A session finishes meanwhile (it writes K1z and K2z: two more sets).
    let (mut op, _) = Operator::start(
        &laq,
        json!({"k1_axes": ["z"], "k2_axes": ["z"], "check_field_before_start": false,
               "comparison": false, "site_difference": {"delta_f_nt": 0.0, "u_nt": 0.1}}),
    )
    .await;
    let end = op.run_to_end().await;
    assert_eq!(end["status"], "done", "{}", end["step"]);
    let (_, take) = laq.post("/api/control/take", json!({})).await;
    assert_eq!(take["holder"], "admin", "{take}");
    let status = laq.status().await;
    let mut imported = status["coefficients"].clone();
    imported["K2z"] = json!(imported["K2z"].as_f64().expect("K2z") * 1.0002);
    let written = laq
        .command(
            json!({"command": "write_coefficients", "coefficients": imported,
                        "origin": {"kind": "import", "file": "LEMI025_new.def"}}),
        )
        .await;
    assert_eq!(written["outcome"], "coefficients_written", "{written}");
    let waiting = eventually(30, "the failure in the outbox", async || {
        let (_, s) = laq.get("/api/archive/status").await;
        // The session's two sets, the session, the import.
        (s["pending"].as_u64() >= Some(4) && !s["last_error"].is_null()).then_some(s)
    })
    .await;
    assert!(
        waiting["last_error"]
            .as_str()
            .unwrap_or_default()
            .contains("cannot be reached"),
        "{waiting}"
    );
    // Retried with back-off: the attempts counted and the next one announced.
    assert!(
        waiting["attempts"].as_u64().is_some_and(|a| a >= 1),
        "{waiting}"
    );
    assert!(waiting["next_attempt"].is_string(), "{waiting}");

    // Back: delivered, exactly once.
    let archive = archive.restart().await;
    let central = archive.admin().await;
    eventually(60, "the outbox emptied", async || {
        let (_, s) = laq.get("/api/archive/status").await;
        (s["pending"] == 0).then_some(s)
    })
    .await;
    let sets = archive_sets(&central, serial).await;
    let local = {
        let (_, l) = laq
            .get(&format!("/api/instruments/{serial}/coefficients"))
            .await;
        l.as_array().cloned().unwrap_or_default()
    };
    let ids = |s: &[Value]| s.iter().map(|v| v["id"].to_string()).collect::<Vec<_>>();
    // Every set exactly once, under the same UUID on both: the read one, the session's, the
    // import.
    assert_eq!(ids(&sets), ids(&local), "{sets:?}");
    assert!(sets.len() >= 3, "{sets:?}");
    assert!(sets.iter().any(|s| s["kind"] == "calibration"), "{sets:?}");
    let last = sets.last().expect("sets");
    assert_eq!(last["kind"], "import");
    assert_eq!(last["note"], "from LEMI025_new.def");
    // The session too, once.
    let (_, sessions) = central
        .get(&format!("/api/instruments/{serial}/calibrations"))
        .await;
    let sessions = sessions.as_array().cloned().unwrap_or_default();
    assert_eq!(sessions.len(), 1, "{sessions:?}");
    assert_eq!(sessions[0]["id"], op.id);
    assert_eq!(sessions[0]["source"], "archive");

    // From another observatory (no instrument of its own, a token of its own), the instrument
    // is found through the archive, its sets named as coming from LAQ.
    let dur_token = token_file(
        TokenStore::DataDir(archive.data_dir()),
        "DUR",
        secrets.path(),
    );
    let elsewhere = TaraturaServer::start(&[
        "--observatory",
        "DUR",
        "--archive-url",
        &url,
        "--archive-token-file",
        dur_token.to_str().expect("UTF-8 path"),
    ])
    .await;
    let dur = elsewhere.admin().await;
    let (_, found) = dur.get(&format!("/api/instruments?serial={serial}")).await;
    assert_eq!(found.as_array().map(Vec::len), Some(1), "{found}");
    assert_eq!(found[0]["source"], "archive", "{found}");
    assert_eq!(found[0]["observatory"], "LAQ");
    let (_, remote_sets) = dur
        .get(&format!("/api/instruments/{serial}/coefficients"))
        .await;
    let remote_sets = remote_sets.as_array().cloned().unwrap_or_default();
    assert_eq!(remote_sets.len(), sets.len(), "{remote_sets:?}");
    assert!(
        remote_sets
            .iter()
            .all(|s| s["source"] == "archive" && s["observatory"] == "LAQ"),
        "{remote_sets:?}"
    );
    // At LAQ itself the same sets are its own, listed once.
    let (_, own) = laq
        .get(&format!("/api/instruments/{serial}/coefficients"))
        .await;
    let own = own.as_array().cloned().unwrap_or_default();
    assert_eq!(own.len(), sets.len(), "{own:?}");
    assert!(own.iter().all(|s| s["source"] == "local"), "{own:?}");
    drop(elsewhere);

    // The token revoked: the next push is refused, and stays queued with the archive's words.
    let revoked = token_cli(TokenStore::DataDir(archive.data_dir()), &["revoke", "LAQ"]);
    assert_eq!(revoked["revoked"], true);
    let mut restored = imported.clone();
    restored["K2z"] = status["coefficients"]["K2z"].clone();
    let written = laq
        .command(
            json!({"command": "write_coefficients", "coefficients": restored,
                        "origin": {"kind": "edit"}}),
        )
        .await;
    assert_eq!(written["outcome"], "coefficients_written", "{written}");
    let refused = eventually(30, "the refusal in the outbox", async || {
        let (_, s) = laq.get("/api/archive/status").await;
        (s["pending"] == 1 && !s["last_error"].is_null()).then_some(s)
    })
    .await;
    assert!(
        refused["last_error"]
            .as_str()
            .unwrap_or_default()
            .contains("revoked"),
        "{refused}"
    );
    assert_eq!(archive_sets(&central, serial).await.len(), sets.len());

    // A crash with the item waiting: after the restart it is still there.
    let mut observatory = observatory;
    observatory.kill9().await;
    let observatory = observatory.restart().await;
    let laq = observatory.admin().await;
    let (_, after) = laq.get("/api/archive/status").await;
    assert_eq!(after["pending"], 1, "{after}");
    assert_eq!(after["configured"], true);
}
