-- PostgreSQL: an instrument's history (as ../0003_history.sql): the observatories, the
-- instruments seen and every coefficient set they held, kept by UUID; `seq` keeps them in the
-- order they were stored here.

CREATE TABLE observatories (
    code        TEXT NOT NULL PRIMARY KEY,
    name        TEXT NOT NULL,
    latitude    DOUBLE PRECISION,
    longitude   DOUBLE PRECISION,
    elevation_m DOUBLE PRECISION,
    -- The observatory this server is at (at most one).
    is_self     BOOLEAN NOT NULL DEFAULT FALSE
);
CREATE UNIQUE INDEX observatories_one_self ON observatories (is_self) WHERE is_self;

CREATE TABLE instruments (
    model         TEXT NOT NULL,
    serial_number BIGINT NOT NULL,
    station       BIGINT,
    observatory   TEXT,
    first_seen    TIMESTAMPTZ NOT NULL,
    last_seen     TIMESTAMPTZ NOT NULL,
    PRIMARY KEY (model, serial_number)
);

CREATE TABLE coefficient_sets (
    seq               BIGSERIAL PRIMARY KEY,
    uuid              TEXT NOT NULL UNIQUE,
    model             TEXT NOT NULL,
    serial_number     BIGINT NOT NULL,
    time              TIMESTAMPTZ NOT NULL,
    kind              TEXT NOT NULL CHECK (kind IN ('read', 'import', 'calibration', 'restore')),
    observatory       TEXT,
    user_name         TEXT NOT NULL,
    calibration_id    BIGINT,
    note              TEXT,
    coefficients_json TEXT NOT NULL,
    def_text          TEXT NOT NULL
);
CREATE INDEX coefficient_sets_by_instrument ON coefficient_sets (model, serial_number, seq);

-- Sessions by instrument: the serial number out of the record, for the history page.
ALTER TABLE calibrations ADD COLUMN serial_number BIGINT;
UPDATE calibrations SET serial_number = (record_json::jsonb #>> '{instrument,serial_number}')::BIGINT;
CREATE INDEX calibrations_by_serial ON calibrations (serial_number, id);
