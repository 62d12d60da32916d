//! One store for every database: [`Store<DB>`] runs the same SQL text on SQLite and on
//! PostgreSQL (`$N` placeholders, one schema since migration 0005) and implements each
//! concern's trait once, for both. What the two databases really do differently is
//! [`Dialect`], in this file: how a writer keeps other writers off a table, and where a
//! statement's count of changed rows is read. Opening each database is in its own file.
//!
//! A new query is a method in its concern's trait and one SQL text in the `impl` beside it. A
//! change of schema is a migration in `server/migrations/` and one with the same number in
//! `server/migrations/postgres/` (the released ones are never edited: sqlx checks their
//! checksums), keeping the two schemas one.
//!
//! The concern traits are implemented as `#[apply(for_every_backend!)] impl<DB: Dialect> …
//! for Store<DB>`: Rust does not carry a trait's `where` clauses to where it is used, so the
//! bounds the queries need (running on the pool and in a transaction, the column types they
//! bind and read) are written once, in that macro, instead of on every `impl`.

use std::future::Future;

use sqlx::{Database, Decode, Encode, Pool, Transaction, Type};

mod archive;
mod audit;
mod calibrations;
mod coefficients;
mod history;
mod outbox;
pub mod postgres;
pub mod sqlite;
mod users;

pub use archive::ArchiveStore;
pub use audit::AuditStore;
pub use calibrations::CalibrationStore;
pub use coefficients::CoefficientStore;
pub use history::HistoryStore;
pub use outbox::OutboxStore;
pub use postgres::PostgresStorage;
pub use sqlite::SqliteStorage;
pub use users::UserStore;

/// The store on one database. Cheap to clone (a connection pool).
#[derive(Debug)]
pub struct Store<DB: Database> {
    pool: Pool<DB>,
}

impl<DB: Database> Clone for Store<DB> {
    fn clone(&self) -> Self {
        Store {
            pool: self.pool.clone(),
        }
    }
}

impl<DB: Database> Store<DB> {
    /// Waits for open connections to finish and closes them (all writes are stored after).
    pub async fn close(&self) {
        self.pool.close().await;
    }

    /// The connection pool, for tests that look at or break the tables directly.
    #[cfg(test)]
    pub(crate) fn pool(&self) -> &Pool<DB> {
        &self.pool
    }

    /// The store on `pool` as its schema stands, migrated or not: for tests that read a
    /// database of an earlier release before migrating it.
    #[cfg(test)]
    pub(crate) fn unmigrated(pool: Pool<DB>) -> Store<DB> {
        Store { pool }
    }
}

/// What SQLite and PostgreSQL do differently, beyond what one SQL text can say.
pub trait Dialect: Database {
    /// Begins a transaction in which this writer is the only one changing `table` until it
    /// ends (readers go on). Where a check and a write must see no other writer between them.
    fn begin_alone_on(
        pool: &Pool<Self>,
        table: &'static str,
    ) -> impl Future<Output = Result<Transaction<'static, Self>, sqlx::Error>> + Send;

    /// How many rows a statement inserted, changed or deleted.
    fn rows_affected(result: &Self::QueryResult) -> u64;
}

/// A Rust type the store binds as a parameter of `DB` and reads from its columns.
pub trait Stored<DB: Database>: for<'q> Encode<'q, DB> + for<'r> Decode<'r, DB> + Type<DB> {}

impl<DB: Database, T> Stored<DB> for T where
    T: for<'q> Encode<'q, DB> + for<'r> Decode<'r, DB> + Type<DB>
{
}

/// Completes `impl<DB: Dialect> Trait for Store<DB> { … }`, given as
/// `#[apply(for_every_backend!)]` on it, with the bounds that make it hold on every database
/// whose driver runs and types what the store's queries need: written once, here.
macro_rules! for_every_backend {
    (
        $(#[$attribute:meta])*
        impl<DB: $Dialect:path> $Trait:ident for $Store:ident<DB> { $($body:tt)* }
    ) => {
        $(#[$attribute])*
        impl<DB: $Dialect> $Trait for $Store<DB>
        where
            for<'c> &'c mut DB::Connection: sqlx::Executor<'c, Database = DB>,
            DB::Arguments: sqlx::IntoArguments<DB>,
            usize: sqlx::ColumnIndex<DB::Row>,
            for<'a> &'a str: sqlx::ColumnIndex<DB::Row> + sqlx::Encode<'a, DB> + sqlx::Type<DB>,
            String: $crate::storage::store::Stored<DB>,
            Option<String>: $crate::storage::store::Stored<DB>,
            i64: $crate::storage::store::Stored<DB>,
            Option<i64>: $crate::storage::store::Stored<DB>,
            Option<f64>: $crate::storage::store::Stored<DB>,
            bool: $crate::storage::store::Stored<DB>,
            chrono::DateTime<chrono::Utc>: $crate::storage::store::Stored<DB>,
            Option<chrono::DateTime<chrono::Utc>>: $crate::storage::store::Stored<DB>,
        {
            $($body)*
        }
    };
}
pub(crate) use for_every_backend;
