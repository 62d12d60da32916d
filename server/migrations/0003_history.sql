-- An instrument's history: the observatories, the instruments seen and every coefficient set
-- they held. Sets are kept by UUID so that the same set has one id in every database it
-- reaches (the archive); insertion order (rowid) keeps them in the order they happened here.

CREATE TABLE observatories (
    code        TEXT NOT NULL PRIMARY KEY,
    name        TEXT NOT NULL,
    latitude    REAL,
    longitude   REAL,
    elevation_m REAL,
    -- The observatory this server is at (at most one).
    is_self     INTEGER NOT NULL DEFAULT 0 CHECK (is_self IN (0, 1))
);
CREATE UNIQUE INDEX observatories_one_self ON observatories (is_self) WHERE is_self = 1;

CREATE TABLE instruments (
    model         TEXT NOT NULL,
    serial_number INTEGER NOT NULL,
    station       INTEGER,
    observatory   TEXT,
    first_seen    TEXT NOT NULL,
    last_seen     TEXT NOT NULL,
    PRIMARY KEY (model, serial_number)
);

CREATE TABLE coefficient_sets (
    seq               INTEGER PRIMARY KEY AUTOINCREMENT,
    uuid              TEXT NOT NULL UNIQUE,
    model             TEXT NOT NULL,
    serial_number     INTEGER NOT NULL,
    time              TEXT NOT NULL,
    kind              TEXT NOT NULL CHECK (kind IN ('read', 'import', 'calibration', 'restore')),
    observatory       TEXT,
    user_name         TEXT NOT NULL,
    calibration_id    INTEGER,
    note              TEXT,
    coefficients_json TEXT NOT NULL,
    def_text          TEXT NOT NULL
);
CREATE INDEX coefficient_sets_by_instrument ON coefficient_sets (model, serial_number, seq);

-- Sessions by instrument: the serial number out of the record, for the history page.
ALTER TABLE calibrations ADD COLUMN serial_number INTEGER;
UPDATE calibrations SET serial_number = json_extract(record_json, '$.instrument.serial_number');
CREATE INDEX calibrations_by_serial ON calibrations (serial_number, id);
