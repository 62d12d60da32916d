-- The shared archive and the way there (see the SQLite twin for the why).

CREATE TABLE archive_tokens (
    name         TEXT NOT NULL PRIMARY KEY,
    token_sha256 TEXT NOT NULL UNIQUE,
    created      TIMESTAMPTZ NOT NULL,
    revoked      TIMESTAMPTZ
);

CREATE TABLE archived_calibrations (
    uuid          TEXT NOT NULL PRIMARY KEY,
    observatory   TEXT NOT NULL,
    serial_number BIGINT,
    received      TIMESTAMPTZ NOT NULL,
    export_json   TEXT NOT NULL
);
CREATE INDEX archived_calibrations_by_serial ON archived_calibrations (serial_number);

CREATE TABLE outbox (
    seq          BIGSERIAL PRIMARY KEY,
    uuid         TEXT NOT NULL UNIQUE,
    payload_json TEXT NOT NULL,
    created      TIMESTAMPTZ NOT NULL,
    attempts     BIGINT NOT NULL DEFAULT 0,
    next_attempt BIGINT NOT NULL DEFAULT 0, -- unix milliseconds
    last_error   TEXT,
    delivered    TIMESTAMPTZ
);
CREATE INDEX outbox_pending ON outbox (seq) WHERE delivered IS NULL;
