//! Black-box tests of `taratura user add|passwd|list` (the real binary, a temp data folder).

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

use serde_json::Value;
use taratura_server::storage::{DATABASE_FILE, SqliteStorage, UserStore};

/// Runs `taratura user <args> --data-dir <dir>`, feeding `stdin` if given.
fn user(dir: &Path, args: &[&str], stdin: Option<&str>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_taratura"))
        .arg("user")
        .args(args)
        .arg("--data-dir")
        .arg(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run the taratura binary");
    let mut input = child.stdin.take().expect("piped stdin");
    if let Some(text) = stdin {
        input.write_all(text.as_bytes()).expect("write stdin");
    }
    drop(input);
    child.wait_with_output().expect("wait for taratura")
}

fn json(output: &Output) -> Value {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("JSON on stdout")
}

/// The one-line error of a failed run.
fn error(output: &Output) -> String {
    assert!(!output.status.success(), "expected a failure");
    assert!(output.stdout.is_empty(), "nothing on stdout");
    let stderr = String::from_utf8(output.stderr.clone()).expect("UTF-8 stderr");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    stderr.trim_end().to_string()
}

async fn password_works(dir: &Path, name: &str, password: &str) -> bool {
    let storage = SqliteStorage::open_existing(dir.join(DATABASE_FILE))
        .await
        .expect("database");
    let user = storage
        .verify_password(name, password)
        .await
        .expect("verify");
    storage.close().await;
    user.is_some()
}

#[tokio::test]
async fn add_generates_a_password_that_logs_in() {
    let dir = tempfile::tempdir().expect("temp dir");
    let data = dir.path().join("data");
    let added = json(&user(&data, &["add", "anna", "--role", "operator"], None));
    assert_eq!(added["name"], "anna");
    assert_eq!(added["role"], "operator");
    let password = added["password"].as_str().expect("generated password");
    assert_eq!(password.len(), 20);
    assert!(data.join(DATABASE_FILE).is_file(), "database created");
    assert!(password_works(&data, "anna", password).await);
    assert!(!password_works(&data, "anna", "something-else").await);
}

#[tokio::test]
async fn add_and_passwd_read_the_password_from_stdin() {
    let dir = tempfile::tempdir().expect("temp dir");
    let added = json(&user(
        dir.path(),
        &["add", "zoe", "--role", "observer", "--password-stdin"],
        Some("first-secret\n"),
    ));
    assert!(
        added.get("password").is_none(),
        "a given password is not echoed"
    );
    assert!(password_works(dir.path(), "zoe", "first-secret").await);

    let changed = json(&user(
        dir.path(),
        &["passwd", "zoe", "--password-stdin"],
        Some("second-secret\r\n"),
    ));
    assert_eq!(changed["name"], "zoe");
    assert_eq!(changed["password_changed"], true);
    assert!(changed.get("password").is_none());
    assert!(password_works(dir.path(), "zoe", "second-secret").await);
    assert!(!password_works(dir.path(), "zoe", "first-secret").await);

    let generated = json(&user(dir.path(), &["passwd", "zoe"], None));
    let password = generated["password"].as_str().expect("generated");
    assert!(password_works(dir.path(), "zoe", password).await);
}

#[test]
fn list_prints_users_by_name_without_secrets() {
    let dir = tempfile::tempdir().expect("temp dir");
    json(&user(
        dir.path(),
        &["add", "zoe", "--role", "observer"],
        None,
    ));
    json(&user(
        dir.path(),
        &["add", "anna", "--role", "operator"],
        None,
    ));
    let listed = json(&user(dir.path(), &["list"], None));
    let users = listed.as_array().expect("array");
    let summary: Vec<(&str, &str)> = users
        .iter()
        .map(|u| {
            (
                u["name"].as_str().expect("name"),
                u["role"].as_str().expect("role"),
            )
        })
        .collect();
    assert_eq!(summary, [("anna", "operator"), ("zoe", "observer")]);
    for user in users {
        let keys: Vec<&String> = user.as_object().expect("object").keys().collect();
        assert_eq!(keys.len(), 3, "{user}");
        assert!(user["created_at"].is_string());
    }
}

#[test]
fn mistakes_are_one_line_errors_naming_the_problem() {
    let dir = tempfile::tempdir().expect("temp dir");
    let missing = dir.path().join("typo");
    assert_eq!(
        error(&user(&missing, &["list"], None)),
        format!(
            "taratura: no database at {} (is --data-dir right?)",
            missing.join(DATABASE_FILE).display()
        )
    );
    assert!(!missing.exists(), "list creates nothing");

    json(&user(
        dir.path(),
        &["add", "anna", "--role", "operator"],
        None,
    ));
    assert_eq!(
        error(&user(
            dir.path(),
            &["add", "Anna", "--role", "observer"],
            None
        )),
        "taratura: user 'Anna' already exists"
    );
    assert_eq!(
        error(&user(dir.path(), &["passwd", "bruno"], None)),
        "taratura: no user 'bruno'"
    );
    assert_eq!(
        error(&user(
            dir.path(),
            &["passwd", "anna", "--password-stdin"],
            Some("short\n")
        )),
        "taratura: password too short: it needs at least 8 characters"
    );
    assert_eq!(
        error(&user(
            dir.path(),
            &["passwd", "anna", "--password-stdin"],
            Some("")
        )),
        "taratura: no password on standard input (--password-stdin reads its first line)"
    );
    assert!(
        error(&user(
            dir.path(),
            &["add", "bad name", "--role", "operator"],
            None
        ))
        .starts_with("taratura: invalid user name \"bad name\": only letters")
    );

    let bad_role = user(dir.path(), &["add", "bruno", "--role", "admin"], None);
    assert!(!bad_role.status.success());
    let stderr = String::from_utf8_lossy(&bad_role.stderr);
    assert!(stderr.contains("unknown role \"admin\""), "{stderr}");
}
