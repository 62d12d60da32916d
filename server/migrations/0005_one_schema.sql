-- One schema for SQLite and PostgreSQL (postgres/0005_one_schema.sql is the other half), so
-- that one SQL text serves both:
-- * user names: a plain key and a unique index on lower(name), as PostgreSQL has, instead of
--   a NOCASE column (every lookup compares lower(name) = lower($1));
-- * login sessions: created_at and expires_at times, like every other time here, instead of
--   unix seconds in created_unix and expires_unix;
-- * the one-self and pending-outbox indexes in PostgreSQL's form.
-- SQLite cannot change a column's collation or name in place: users and sessions are rebuilt
-- and their rows copied. Sessions are rebuilt first and dropped before users, so that dropping
-- users cascades to no session.

CREATE TABLE users_new (
    name          TEXT NOT NULL PRIMARY KEY,
    role          TEXT NOT NULL CHECK (role IN ('operator', 'observer')),
    password_hash TEXT NOT NULL,
    created_at    TEXT NOT NULL
);
INSERT INTO users_new (name, role, password_hash, created_at)
    SELECT name, role, password_hash, created_at FROM users;

-- RFC 3339 in UTC, as the store writes times (the range kept inside years 0000-9999).
CREATE TABLE sessions_new (
    token_sha256 TEXT NOT NULL PRIMARY KEY,
    user_name    TEXT NOT NULL REFERENCES users_new (name) ON DELETE CASCADE,
    created_at   TEXT NOT NULL,
    expires_at   TEXT NOT NULL
);
INSERT INTO sessions_new (token_sha256, user_name, created_at, expires_at)
    SELECT sessions.token_sha256, users.name,
           strftime('%Y-%m-%dT%H:%M:%S+00:00', max(-62167219200, min(253402300799, sessions.created_unix)), 'unixepoch'),
           strftime('%Y-%m-%dT%H:%M:%S+00:00', max(-62167219200, min(253402300799, sessions.expires_unix)), 'unixepoch')
    FROM sessions JOIN users ON users.name = sessions.user_name;

DROP TABLE sessions;
DROP TABLE users;
-- Renaming users_new also renames it in sessions_new's foreign key.
ALTER TABLE users_new RENAME TO users;
ALTER TABLE sessions_new RENAME TO sessions;
CREATE UNIQUE INDEX users_name_lower ON users (lower(name));
CREATE INDEX sessions_by_user ON sessions (user_name);

DROP INDEX observatories_one_self;
CREATE UNIQUE INDEX observatories_one_self ON observatories (is_self) WHERE is_self;

DROP INDEX outbox_pending;
CREATE INDEX outbox_pending ON outbox (seq) WHERE delivered IS NULL;
