-- Users, login sessions, the audit trail and coefficient snapshots.
-- Times are RFC 3339 text, except session times (unix seconds, compared in SQL).

CREATE TABLE users (
    name          TEXT NOT NULL PRIMARY KEY COLLATE NOCASE,
    role          TEXT NOT NULL CHECK (role IN ('operator', 'observer')),
    password_hash TEXT NOT NULL,
    created_at    TEXT NOT NULL
);

CREATE TABLE sessions (
    token_sha256 TEXT NOT NULL PRIMARY KEY,
    user_name    TEXT NOT NULL REFERENCES users (name) ON DELETE CASCADE,
    created_unix INTEGER NOT NULL,
    expires_unix INTEGER NOT NULL
);
CREATE INDEX sessions_by_user ON sessions (user_name);

CREATE TABLE audit_log (
    id        INTEGER PRIMARY KEY AUTOINCREMENT,
    time      TEXT NOT NULL,
    user_name TEXT NOT NULL,
    command   TEXT NOT NULL,
    arguments TEXT NOT NULL, -- JSON
    outcome   TEXT NOT NULL,
    ok        INTEGER NOT NULL CHECK (ok IN (0, 1))
);

CREATE TABLE coefficient_snapshots (
    id                INTEGER PRIMARY KEY AUTOINCREMENT,
    instrument        TEXT NOT NULL,
    time              TEXT NOT NULL,
    user_name         TEXT NOT NULL,
    reason            TEXT NOT NULL,
    coefficients_json TEXT NOT NULL,
    def_text          TEXT NOT NULL
);
CREATE INDEX snapshots_by_instrument ON coefficient_snapshots (instrument, id);
