//! `taratura archive token add|revoke|list`: the observatories' tokens of an archive (JSON on
//! stdout). A token is printed once, when it is made; the database keeps only its SHA-256.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use serde_json::{Value, json};

use super::serve::DEFAULT_DATA_DIR;
use crate::auth::token::{new_session_token, token_hash};
use crate::storage::DATABASE_FILE;
use crate::storage::connect::{DatabaseUrl, open};

#[derive(Debug, Args)]
pub struct ArchiveArgs {
    #[command(subcommand)]
    pub command: ArchiveCommand,
}

#[derive(Debug, Subcommand)]
pub enum ArchiveCommand {
    /// Archive tokens, one per observatory.
    Token(TokenArgs),
}

#[derive(Debug, Args)]
pub struct TokenArgs {
    #[command(subcommand)]
    pub command: TokenCommand,
    /// The archive's database (`postgres://…` or `sqlite:PATH`); by default the SQLite file in
    /// `--data-dir`.
    #[arg(long, global = true, value_parser = DatabaseUrl::parse)]
    pub database: Option<DatabaseUrl>,
    /// Folder of the server's data, when no `--database` is given.
    #[arg(long, global = true, default_value = DEFAULT_DATA_DIR)]
    pub data_dir: PathBuf,
}

#[derive(Debug, Subcommand)]
pub enum TokenCommand {
    /// Issue a token for an observatory: prints `{"name", "token"}` (the token only now).
    Add {
        /// The observatory's name (its IAGA code, e.g. LAQ).
        name: String,
    },
    /// Revoke an observatory's token: its pushes are refused from now on.
    Revoke { name: String },
    /// The tokens: `[{"name", "created", "revoked"}]`.
    List,
}

pub fn run(args: ArchiveArgs) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Runtime::new().context("starting the async runtime")?;
    let json = runtime.block_on(execute(args))?;
    println!("{json}");
    Ok(())
}

pub async fn execute(args: ArchiveArgs) -> anyhow::Result<Value> {
    let ArchiveCommand::Token(args) = args.command;
    let url = args
        .database
        .clone()
        .unwrap_or_else(|| DatabaseUrl::Sqlite(args.data_dir.join(DATABASE_FILE)));
    if let DatabaseUrl::Sqlite(path) = &url
        && !path.is_file()
    {
        bail!(
            "no database at {} (is --database or --data-dir right?)",
            path.display()
        );
    }
    let storage = open(&url).await?;
    let now = chrono::Utc::now();
    Ok(match args.command {
        TokenCommand::Add { name } => {
            let name = name.trim().to_string();
            if name.is_empty() || name.len() > 64 || name.chars().any(char::is_whitespace) {
                bail!(
                    "{name:?} is not a token name: one word, at most 64 characters (the observatory's IAGA code)"
                );
            }
            let token = new_session_token();
            storage
                .add_archive_token(&name, &token_hash(&token), now)
                .await?;
            json!({"name": name, "token": token})
        }
        TokenCommand::Revoke { name } => {
            if !storage.revoke_archive_token(&name, now).await? {
                bail!("no token in force named {name:?}");
            }
            json!({"name": name, "revoked": true})
        }
        TokenCommand::List => serde_json::to_value(storage.list_archive_tokens().await?)?,
    })
}
