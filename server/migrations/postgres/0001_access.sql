-- PostgreSQL: users, login sessions, the audit trail and coefficient snapshots (the same
-- tables as ../0001_access.sql for SQLite, in this dialect).
-- User names are unique without regard to case (no citext): a unique index on lower(name),
-- and every lookup compares lower(name) = lower($1).

CREATE TABLE users (
    name          TEXT NOT NULL PRIMARY KEY,
    role          TEXT NOT NULL CHECK (role IN ('operator', 'observer')),
    password_hash TEXT NOT NULL,
    created_at    TIMESTAMPTZ NOT NULL
);
CREATE UNIQUE INDEX users_name_lower ON users (lower(name));

CREATE TABLE sessions (
    token_sha256 TEXT NOT NULL PRIMARY KEY,
    user_name    TEXT NOT NULL REFERENCES users (name) ON DELETE CASCADE,
    created_at   TIMESTAMPTZ NOT NULL,
    expires_at   TIMESTAMPTZ NOT NULL
);
CREATE INDEX sessions_by_user ON sessions (user_name);

CREATE TABLE audit_log (
    id        BIGSERIAL PRIMARY KEY,
    time      TIMESTAMPTZ NOT NULL,
    user_name TEXT NOT NULL,
    command   TEXT NOT NULL,
    arguments TEXT NOT NULL, -- JSON, as written (jsonb would reorder keys)
    outcome   TEXT NOT NULL,
    ok        BOOLEAN NOT NULL
);

CREATE TABLE coefficient_snapshots (
    id                BIGSERIAL PRIMARY KEY,
    instrument        TEXT NOT NULL,
    time              TIMESTAMPTZ NOT NULL,
    user_name         TEXT NOT NULL,
    reason            TEXT NOT NULL,
    -- JSON text: serde_json writes the shortest form that reads back bit for bit.
    coefficients_json TEXT NOT NULL,
    def_text          TEXT NOT NULL
);
CREATE INDEX snapshots_by_instrument ON coefficient_snapshots (instrument, id);
