//! Opening the store a `--database` names: `sqlite:PATH` (or a plain path) for an
//! observatory's own file, `postgres://…` for the shared archive.

use std::sync::Arc;

use super::{SqliteStorage, Storage, StorageError};

/// What `--database` names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DatabaseUrl {
    Sqlite(std::path::PathBuf),
    Postgres(String),
}

impl DatabaseUrl {
    pub fn parse(text: &str) -> Result<DatabaseUrl, String> {
        let text = text.trim();
        if text.starts_with("postgres://") || text.starts_with("postgresql://") {
            return Ok(DatabaseUrl::Postgres(text.to_string()));
        }
        let path = text
            .strip_prefix("sqlite://")
            .or_else(|| text.strip_prefix("sqlite:"))
            .unwrap_or(text);
        if path.is_empty() {
            return Err("--database: give sqlite:PATH or postgres://USER@HOST/NAME".into());
        }
        if path.contains("://") {
            return Err(format!(
                "--database {text:?}: only sqlite:PATH and postgres://… are known"
            ));
        }
        Ok(DatabaseUrl::Sqlite(path.into()))
    }
}

/// Opens (creating and migrating as needed) the store `url` names.
pub async fn open(url: &DatabaseUrl) -> Result<Arc<dyn Storage>, StorageError> {
    match url {
        DatabaseUrl::Sqlite(path) => Ok(Arc::new(SqliteStorage::open(path).await?)),
        DatabaseUrl::Postgres(url) => Ok(Arc::new(super::PostgresStorage::connect(url).await?)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_name_their_backend() {
        assert_eq!(
            DatabaseUrl::parse("postgres://taratura@db/archive"),
            Ok(DatabaseUrl::Postgres(
                "postgres://taratura@db/archive".into()
            ))
        );
        assert_eq!(
            DatabaseUrl::parse("sqlite:data/taratura.sqlite"),
            Ok(DatabaseUrl::Sqlite("data/taratura.sqlite".into()))
        );
        assert_eq!(
            DatabaseUrl::parse("sqlite:///tmp/a.sqlite"),
            Ok(DatabaseUrl::Sqlite("/tmp/a.sqlite".into()))
        );
        assert_eq!(
            DatabaseUrl::parse("data/x.sqlite"),
            Ok(DatabaseUrl::Sqlite("data/x.sqlite".into()))
        );
        assert!(DatabaseUrl::parse("mysql://x").is_err());
        assert!(DatabaseUrl::parse("").is_err());
    }
}
