//! `taratura serve --data-dir`: the first start creates the operator `admin` and prints its
//! password once, before the "listening" line; later starts print nothing of the sort.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

use taratura_server::storage::{DATABASE_FILE, SqliteStorage, UserStore};

/// Starts the server, returns the stdout lines up to and including "taratura listening on",
/// and stops it.
fn start_and_stop(data_dir: &Path) -> Vec<String> {
    let mut child: Child = Command::new(env!("CARGO_BIN_EXE_taratura"))
        .args(["serve", "--listen", "127.0.0.1:0", "--data-dir"])
        .arg(data_dir)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start taratura serve");
    let stdout = child.stdout.take().expect("piped stdout");
    let mut lines = Vec::new();
    for line in BufReader::new(stdout).lines() {
        let line = line.expect("read stdout");
        let done = line.starts_with("taratura listening on http://");
        lines.push(line);
        if done {
            break;
        }
    }
    child.kill().expect("stop the server");
    child.wait().expect("wait for the server");
    lines
}

#[tokio::test]
async fn the_first_start_prints_the_admin_password_once() {
    let dir = tempfile::tempdir().expect("temp dir");
    let data = dir.path().join("site-data");
    let first = start_and_stop(&data);
    assert_eq!(first.len(), 2, "{first:?}");
    assert!(first[1].starts_with("taratura listening on http://127.0.0.1:"));
    let notice = first[0]
        .strip_prefix("first start: created operator 'admin' with password ")
        .expect("the first-start line");
    let (password, rest) = notice.split_once(' ').expect("password then advice");
    assert_eq!(rest, "— change it with 'taratura user passwd admin'");
    assert_eq!(password.len(), 20);

    let storage = SqliteStorage::open_existing(data.join(DATABASE_FILE))
        .await
        .expect("database in the data folder");
    let admin = storage
        .verify_password("admin", password)
        .await
        .expect("verify")
        .expect("the printed password works");
    assert_eq!(admin.role, taratura_shared::api::Role::Operator);
    storage.close().await;

    let second = start_and_stop(&data);
    assert_eq!(second.len(), 1, "{second:?}");
    assert!(second[0].starts_with("taratura listening on http://"));
}
