-- Calibration sessions hosted by the server, and every entry of their history.
-- A session's record (configuration, procedure, what the session last set on the instrument,
-- a measurement in progress) is one JSON document, rewritten in the same transaction as the
-- entry that changed it; each entry keeps the procedure's JSON as it was after it, so any
-- session can be recomputed from its own records.

CREATE TABLE calibrations (
    id             INTEGER PRIMARY KEY AUTOINCREMENT,
    instrument_key TEXT NOT NULL,
    status         TEXT NOT NULL CHECK (status IN ('active', 'done', 'aborted')),
    operator       TEXT NOT NULL,
    started        TEXT NOT NULL,
    finished       TEXT,
    record_json    TEXT NOT NULL
);
-- At most one active session per instrument, enforced by the database itself.
CREATE UNIQUE INDEX calibrations_one_active ON calibrations (instrument_key) WHERE status = 'active';

CREATE TABLE calibration_entries (
    calibration_id INTEGER NOT NULL REFERENCES calibrations (id),
    seq            INTEGER NOT NULL,
    time           TEXT NOT NULL,
    user_name      TEXT NOT NULL,
    entry_json     TEXT NOT NULL,
    procedure_json TEXT NOT NULL,
    PRIMARY KEY (calibration_id, seq)
);
