-- The shared archive and the way there.
-- On the archive: one token per observatory (only its SHA-256 kept), revocable; the sessions
-- observatories pushed, whole, by UUID.
-- On an observatory: the outbox, every set and finished session waiting for the archive, in
-- the order they happened, with the attempts made and the last error.

CREATE TABLE archive_tokens (
    name         TEXT NOT NULL PRIMARY KEY,
    token_sha256 TEXT NOT NULL UNIQUE,
    created      TEXT NOT NULL,
    revoked      TEXT
);

CREATE TABLE archived_calibrations (
    uuid          TEXT NOT NULL PRIMARY KEY,
    observatory   TEXT NOT NULL,
    serial_number INTEGER,
    received      TEXT NOT NULL,
    export_json   TEXT NOT NULL
);
CREATE INDEX archived_calibrations_by_serial ON archived_calibrations (serial_number);

CREATE TABLE outbox (
    seq          INTEGER PRIMARY KEY AUTOINCREMENT,
    uuid         TEXT NOT NULL UNIQUE,
    payload_json TEXT NOT NULL,
    created      TEXT NOT NULL,
    attempts     INTEGER NOT NULL DEFAULT 0,
    next_attempt INTEGER NOT NULL DEFAULT 0, -- unix milliseconds
    last_error   TEXT,
    delivered    TEXT
);
CREATE INDEX outbox_pending ON outbox (delivered, seq);
