//! The store on a PostgreSQL database (the shared archive's), its schema migrations compiled
//! into the binary from `server/migrations/postgres/`.
//!
//! Behaviour and errors are SQLite's, with one difference of resolution: PostgreSQL keeps
//! times to the microsecond, so a time given with nanoseconds comes back truncated (the times
//! the store makes itself, such as a user's creation, are truncated on every database before
//! they are returned, so what `create_user` returns is what `get_user` reads).

use std::str::FromStr;

use sqlx::postgres::{PgConnectOptions, PgPoolOptions, PgQueryResult};
use sqlx::{AssertSqlSafe, Pool, Postgres, Transaction};

use super::{Dialect, Store};
use crate::storage::StorageError;

/// The store on PostgreSQL.
pub type PostgresStorage = Store<Postgres>;

/// Connections kept open to the database at most.
const MAX_CONNECTIONS: u32 = 8;

impl Dialect for Postgres {
    /// Several servers may write one archive at once: the table is locked against other
    /// writers (not readers) until the transaction ends.
    async fn begin_alone_on(
        pool: &Pool<Postgres>,
        table: &'static str,
    ) -> Result<Transaction<'static, Postgres>, sqlx::Error> {
        let mut transaction = pool.begin().await?;
        // `table` is one of the store's own names (a `&'static str`), never input.
        sqlx::query(AssertSqlSafe(format!(
            "LOCK TABLE {table} IN EXCLUSIVE MODE"
        )))
        .execute(&mut *transaction)
        .await?;
        Ok(transaction)
    }

    fn rows_affected(result: &PgQueryResult) -> u64 {
        result.rows_affected()
    }
}

impl Store<Postgres> {
    /// Connects to the database at `url` (`postgres://user:password@host:port/database`) and
    /// brings its schema up to date. Errors name the URL, without its password.
    pub async fn connect(url: &str) -> Result<PostgresStorage, StorageError> {
        let connect_error = |source| StorageError::Connect {
            target: without_password(url),
            source,
        };
        let options = PgConnectOptions::from_str(url).map_err(connect_error)?;
        let pool = PgPoolOptions::new()
            .max_connections(MAX_CONNECTIONS)
            .connect_with(options)
            .await
            .map_err(connect_error)?;
        sqlx::migrate!("./migrations/postgres").run(&pool).await?;
        Ok(Store { pool })
    }
}

/// `url` with the password (if any) replaced by `***`, for messages and logs.
pub fn without_password(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_string();
    };
    // The user information ends at the last '@' before the host's path.
    let authority_end = rest.find(['/', '?']).unwrap_or(rest.len());
    let authority = &rest[..authority_end];
    let Some(at) = authority.rfind('@') else {
        return url.to_string();
    };
    let user_info = &authority[..at];
    match user_info.split_once(':') {
        Some((user, _password)) => {
            format!("{scheme}://{user}:***{}", &rest[at..])
        }
        None => url.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use taratura_shared::api::Role;

    use super::{PostgresStorage, without_password};
    use crate::storage::UserStore;
    use crate::storage::tests::Tables;
    use crate::storage::tests::pg_cluster::TestDatabase;

    #[tokio::test]
    async fn connecting_again_keeps_the_data_and_applies_no_migration_twice() {
        let Some(database) = TestDatabase::create().await else {
            return;
        };
        database
            .storage()
            .create_user("anna", Role::Operator, "anna-password")
            .await
            .expect("create");
        let again = PostgresStorage::connect(database.url())
            .await
            .expect("connect again");
        assert!(
            again
                .verify_password("ANNA", "anna-password")
                .await
                .expect("verify")
                .is_some()
        );
        assert_eq!(
            again.migrations_applied().await.expect("migrations"),
            [1, 2, 3, 4, 5]
        );
        again.close().await;
    }

    #[test]
    fn urls_lose_only_their_password() {
        assert_eq!(
            without_password("postgres://anna:s3cr@t@db.example:5432/taratura?sslmode=disable"),
            "postgres://anna:***@db.example:5432/taratura?sslmode=disable"
        );
        assert_eq!(
            without_password("postgres://anna@localhost/taratura"),
            "postgres://anna@localhost/taratura"
        );
        assert_eq!(
            without_password("postgres://localhost/x@y"),
            "postgres://localhost/x@y"
        );
        assert_eq!(without_password("not a url"), "not a url");
    }

    #[tokio::test]
    async fn a_connection_error_names_the_url_without_its_password() {
        let err = super::PostgresStorage::connect("postgres://anna:hunter22@127.0.0.1:port/db")
            .await
            .expect_err("the port is not a number");
        let message = err.to_string();
        assert!(
            message.starts_with(
                "cannot connect to the database postgres://anna:***@127.0.0.1:port/db: "
            ),
            "{message}"
        );
        assert!(!message.contains("hunter22"), "{message}");
    }
}
