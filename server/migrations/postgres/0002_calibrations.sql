-- PostgreSQL: calibration sessions hosted by the server, and every entry of their history
-- (as ../0002_calibrations.sql). A session's record is one JSON document, rewritten in the
-- same transaction as the entry that changed it.

CREATE TABLE calibrations (
    id             BIGSERIAL PRIMARY KEY,
    instrument_key TEXT NOT NULL,
    status         TEXT NOT NULL CHECK (status IN ('active', 'done', 'aborted')),
    operator       TEXT NOT NULL,
    started        TIMESTAMPTZ NOT NULL,
    finished       TIMESTAMPTZ,
    record_json    TEXT NOT NULL
);
-- At most one active session per instrument, enforced by the database itself.
CREATE UNIQUE INDEX calibrations_one_active ON calibrations (instrument_key) WHERE status = 'active';

CREATE TABLE calibration_entries (
    calibration_id BIGINT NOT NULL REFERENCES calibrations (id),
    seq            BIGINT NOT NULL,
    time           TIMESTAMPTZ NOT NULL,
    user_name      TEXT NOT NULL,
    entry_json     TEXT NOT NULL,
    procedure_json TEXT NOT NULL,
    PRIMARY KEY (calibration_id, seq)
);
