//! The store on an embedded SQLite file (`<data-dir>/taratura.sqlite`), its schema migrations
//! compiled into the binary from `server/migrations/`.

use std::future::Future;
use std::path::Path;
use std::str::FromStr;
use std::time::Duration;

use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteQueryResult,
    SqliteSynchronous,
};
use sqlx::{Pool, Sqlite, SqlitePool, Transaction};

use super::{Dialect, Store};
use crate::storage::StorageError;

/// The store on SQLite.
pub type SqliteStorage = Store<Sqlite>;

/// How long a writer waits for another (e.g. `taratura user add` while the server runs).
const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

impl Dialect for Sqlite {
    /// SQLite has one writer at a time anyway: take the write lock now, not at the first
    /// write (a deferred transaction that read first could not then write in WAL mode).
    fn begin_alone_on(
        pool: &Pool<Sqlite>,
        _table: &'static str,
    ) -> impl Future<Output = Result<Transaction<'static, Sqlite>, sqlx::Error>> + Send {
        pool.begin_with("BEGIN IMMEDIATE")
    }

    fn rows_affected(result: &SqliteQueryResult) -> u64 {
        result.rows_affected()
    }
}

impl Store<Sqlite> {
    /// Opens (creating the file and its parent folders if needed) and migrates the database
    /// at `path`, in WAL mode.
    pub async fn open(path: impl AsRef<Path>) -> Result<SqliteStorage, StorageError> {
        let path = path.as_ref();
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|source| StorageError::CreateDir {
                path: parent.to_path_buf(),
                source,
            })?;
        }
        let options = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            // With WAL, NORMAL loses at most the last commits on power loss, never consistency.
            .synchronous(SqliteSynchronous::Normal)
            .foreign_keys(true)
            .busy_timeout(BUSY_TIMEOUT);
        let pool = SqlitePoolOptions::new()
            .max_connections(4)
            .connect_with(options)
            .await
            .map_err(|source| StorageError::Open {
                path: path.to_path_buf(),
                source,
            })?;
        Self::migrated(pool).await
    }

    /// Like [`Store::open`], but refuses to create a database that is not there yet (for
    /// commands that only make sense on an existing one, so a mistyped `--data-dir` is
    /// reported instead of silently starting afresh).
    pub async fn open_existing(path: impl AsRef<Path>) -> Result<SqliteStorage, StorageError> {
        let path = path.as_ref();
        if !path.is_file() {
            return Err(StorageError::NoDatabase(path.to_path_buf()));
        }
        Self::open(path).await
    }

    /// A private database in memory, gone when the storage is dropped (tests).
    pub async fn in_memory() -> Result<SqliteStorage, StorageError> {
        let options = SqliteConnectOptions::from_str("sqlite::memory:")?.foreign_keys(true);
        // Every connection to `:memory:` is a different database: keep exactly one, forever.
        let pool = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .idle_timeout(None)
            .max_lifetime(None)
            .connect_with(options)
            .await?;
        Self::migrated(pool).await
    }

    async fn migrated(pool: SqlitePool) -> Result<SqliteStorage, StorageError> {
        sqlx::migrate!("./migrations").run(&pool).await?;
        Ok(Store { pool })
    }
}
