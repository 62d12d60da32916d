//! `taratura user add|passwd|list`: manage the server's users in `<data-dir>/taratura.sqlite`
//! (safe while the server runs: SQLite in WAL mode with a busy timeout).

use std::io::BufRead;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use serde_json::{Value, json};
use taratura_shared::api::Role;

use super::serve::DEFAULT_DATA_DIR;
use crate::auth::password::generate_password;
use crate::storage::{DATABASE_FILE, SqliteStorage, UserStore};

#[derive(Debug, Args)]
pub struct UserArgs {
    #[command(subcommand)]
    pub command: UserCommand,
    /// Folder of the server's data (the same as `serve --data-dir`).
    #[arg(long, global = true, default_value = DEFAULT_DATA_DIR)]
    pub data_dir: PathBuf,
}

#[derive(Debug, Subcommand)]
pub enum UserCommand {
    /// Create a user. Prints the user as JSON, with a generated `password` unless
    /// `--password-stdin` is given.
    Add {
        /// User name: letters, digits, '.', '_', '-'.
        name: String,
        /// operator (may change the instrument) or observer (sees everything live).
        #[arg(long)]
        role: Role,
        /// Read the password from the first line of standard input instead of generating one.
        #[arg(long)]
        password_stdin: bool,
    },
    /// Set a user's password (ends the user's login sessions). Prints a generated `password`
    /// unless `--password-stdin` is given.
    Passwd {
        name: String,
        /// Read the password from the first line of standard input instead of generating one.
        #[arg(long)]
        password_stdin: bool,
    },
    /// Print all users as a JSON array.
    List,
}

pub fn run(args: UserArgs) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Runtime::new().context("starting the async runtime")?;
    let json = runtime.block_on(execute(args, &mut std::io::stdin().lock()))?;
    println!("{json}");
    Ok(())
}

/// Runs one subcommand against the database in `args.data_dir`, reading a password from
/// `stdin` if asked; returns the JSON to print.
pub async fn execute(args: UserArgs, stdin: &mut impl BufRead) -> anyhow::Result<Value> {
    let database = args.data_dir.join(DATABASE_FILE);
    match args.command {
        UserCommand::Add {
            name,
            role,
            password_stdin,
        } => {
            let password = password_stdin.then(|| read_password(stdin)).transpose()?;
            let storage = SqliteStorage::open(&database).await?;
            let result = add(&storage, &name, role, password).await;
            storage.close().await;
            result
        }
        UserCommand::Passwd {
            name,
            password_stdin,
        } => {
            let password = password_stdin.then(|| read_password(stdin)).transpose()?;
            let storage = open_existing(&database).await?;
            let result = passwd(&storage, &name, password).await;
            storage.close().await;
            result
        }
        UserCommand::List => {
            let storage = open_existing(&database).await?;
            let result = list(&storage).await;
            storage.close().await;
            result
        }
    }
}

async fn open_existing(database: &Path) -> anyhow::Result<SqliteStorage> {
    Ok(SqliteStorage::open_existing(database).await?)
}

/// The first line of `stdin` without its line ending.
fn read_password(stdin: &mut impl BufRead) -> anyhow::Result<String> {
    let mut line = String::new();
    stdin
        .read_line(&mut line)
        .context("reading the password from standard input")?;
    let password = line.trim_end_matches(['\n', '\r']);
    if password.is_empty() {
        bail!("no password on standard input (--password-stdin reads its first line)");
    }
    Ok(password.to_string())
}

/// Creates the user; with `password` `None`, generates one and includes it in the JSON.
pub async fn add(
    storage: &dyn UserStore,
    name: &str,
    role: Role,
    password: Option<String>,
) -> anyhow::Result<Value> {
    let (password, generated) = match password {
        Some(password) => (password, false),
        None => (generate_password(), true),
    };
    let user = storage.create_user(name, role, &password).await?;
    let mut json = serde_json::to_value(&user)?;
    if generated {
        json["password"] = Value::String(password);
    }
    Ok(json)
}

/// Sets the password; with `password` `None`, generates one and includes it in the JSON.
pub async fn passwd(
    storage: &dyn UserStore,
    name: &str,
    password: Option<String>,
) -> anyhow::Result<Value> {
    let (password, generated) = match password {
        Some(password) => (password, false),
        None => (generate_password(), true),
    };
    storage.set_password(name, &password).await?;
    let canonical = storage
        .get_user(name)
        .await?
        .map_or_else(|| name.to_string(), |user| user.name);
    let mut json = json!({ "name": canonical, "password_changed": true });
    if generated {
        json["password"] = Value::String(password);
    }
    Ok(json)
}

/// All users: `[{name, role, created_at}]` by name.
pub async fn list(storage: &dyn UserStore) -> anyhow::Result<Value> {
    Ok(serde_json::to_value(storage.list_users().await?)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    async fn storage() -> SqliteStorage {
        SqliteStorage::in_memory().await.expect("database")
    }

    #[tokio::test]
    async fn add_generates_and_reports_a_working_password() {
        let storage = storage().await;
        let json = add(&storage, "anna", Role::Operator, None)
            .await
            .expect("add");
        assert_eq!(json["name"], "anna");
        assert_eq!(json["role"], "operator");
        let password = json["password"].as_str().expect("generated password");
        assert_eq!(password.len(), 20);
        assert!(
            storage
                .verify_password("anna", password)
                .await
                .expect("verify")
                .is_some()
        );
    }

    #[tokio::test]
    async fn add_with_a_given_password_does_not_echo_it() {
        let storage = storage().await;
        let json = add(&storage, "zoe", Role::Observer, Some("zoe-secret".into()))
            .await
            .expect("add");
        assert!(json.get("password").is_none(), "{json}");
        assert_eq!(json["role"], "observer");
        assert!(
            storage
                .verify_password("zoe", "zoe-secret")
                .await
                .expect("verify")
                .is_some()
        );
    }

    #[tokio::test]
    async fn passwd_changes_the_password_of_the_named_user() {
        let storage = storage().await;
        add(
            &storage,
            "anna",
            Role::Operator,
            Some("old-password".into()),
        )
        .await
        .expect("add");
        let json = passwd(&storage, "ANNA", None).await.expect("passwd");
        assert_eq!(json["name"], "anna");
        assert_eq!(json["password_changed"], true);
        let password = json["password"].as_str().expect("generated");
        let verify = |p: String| {
            let storage = storage.clone();
            async move { storage.verify_password("anna", &p).await.expect("verify") }
        };
        assert!(verify(password.to_string()).await.is_some());
        assert!(verify("old-password".into()).await.is_none());

        let err = passwd(&storage, "bruno", Some("whatever-pw".into()))
            .await
            .expect_err("unknown user");
        assert_eq!(err.to_string(), "no user 'bruno'");
    }

    #[tokio::test]
    async fn list_is_a_json_array_by_name() {
        let storage = storage().await;
        assert_eq!(list(&storage).await.expect("list"), json!([]));
        add(&storage, "zoe", Role::Observer, None)
            .await
            .expect("add");
        add(&storage, "anna", Role::Operator, None)
            .await
            .expect("add");
        let json = list(&storage).await.expect("list");
        let names: Vec<&str> = json
            .as_array()
            .expect("array")
            .iter()
            .map(|u| u["name"].as_str().expect("name"))
            .collect();
        assert_eq!(names, ["anna", "zoe"]);
    }

    #[test]
    fn the_password_is_the_first_line_without_its_ending() {
        let mut input = "s3cret pass\r\nsecond line\n".as_bytes();
        assert_eq!(read_password(&mut input).expect("line"), "s3cret pass");
        let mut input = "no newline".as_bytes();
        assert_eq!(read_password(&mut input).expect("line"), "no newline");
        for empty in ["", "\n", "\r\n"] {
            let err = read_password(&mut empty.as_bytes()).expect_err("empty");
            assert!(err.to_string().contains("no password on standard input"));
        }
    }
}
