-- Phone recordings (issue 15, docs/model.md#field-measurement): `trials.format` may be
-- 'imu' (a phone's or IMU's accelerometer export), `predictions.source` may be
-- 'measured_imu', and the field analysis of a recording is stored in `imu_results`.
--
-- SQLite cannot alter a CHECK constraint, so `trials` and `predictions` are rebuilt
-- (SQLite's 12-step procedure, https://www.sqlite.org/lang_altertable.html#otheralter),
-- keeping every row, as migration 20261214000004_c3d_format.sql did: sqlx runs this file
-- in one transaction, where `PRAGMA foreign_keys = OFF` is a no-op, so DROP TABLE trials
-- would cascade into the tables that refer to it; their rows are set aside in temporary
-- tables and put back once the new table (same ids) is in place.
--
-- What refers to trials now: the foreign keys of trial_uploads, trial_results, fits and
-- jobs, the index trials_by_horse and the UNIQUE (horse_id, sha256) constraint. What
-- refers to predictions: the three generation triggers (recreated below). No view.

PRAGMA defer_foreign_keys = ON;

CREATE TEMP TABLE saved_trial_uploads AS SELECT * FROM trial_uploads;
CREATE TEMP TABLE saved_trial_results AS SELECT * FROM trial_results;
CREATE TEMP TABLE saved_fits AS SELECT * FROM fits;
CREATE TEMP TABLE saved_jobs AS SELECT * FROM jobs WHERE trial_id IS NOT NULL;

CREATE TABLE trials_new (
    id              TEXT    NOT NULL PRIMARY KEY,
    horse_id        TEXT    NOT NULL REFERENCES horses (id) ON DELETE CASCADE,
    status          TEXT    NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed')),
    -- why the trial failed, in words (status 'failed'); the last transient error while retrying
    error           TEXT,
    file_name       TEXT,
    content_type    TEXT    NOT NULL,
    -- how the raw bytes are parsed: 'csv', 'json', 'c3d' (lab trials) or 'imu' (a phone
    -- recording, ingest::imu)
    format          TEXT    NOT NULL CHECK (format IN ('csv', 'json', 'c3d', 'imu')),
    sha256          TEXT    NOT NULL,
    size_bytes      INTEGER NOT NULL,
    -- the metadata fields as given (JSON object of strings): re-parsed with the raw bytes on
    -- reprocessing (for C3D also the options `axes` and `travel`)
    metadata_fields TEXT    NOT NULL,
    -- the parsed metadata, defaults applied (JSON: ingest::Metadata for a lab trial,
    -- ingest::imu::ImuMetadata for a phone recording)
    metadata        TEXT    NOT NULL,
    -- request options that are not metadata (JSON: marker_map, model)
    options         TEXT    NOT NULL,
    -- 'left' or 'right' for a lab trial; 'none' for a phone recording (no side is seen)
    side            TEXT    NOT NULL,
    sample_rate_hz  REAL    NOT NULL,
    row_count       INTEGER NOT NULL,
    -- warnings found at upload (JSON array of strings)
    warnings        TEXT    NOT NULL,
    created_at      TEXT    NOT NULL,
    updated_at      TEXT    NOT NULL,
    excluded        INTEGER NOT NULL DEFAULT 0 CHECK (excluded IN (0, 1)),
    recorded_at     TEXT,
    -- the same bytes uploaded twice for one horse are the same trial
    UNIQUE (horse_id, sha256)
) STRICT;

INSERT INTO trials_new (id, horse_id, status, error, file_name, content_type, format, sha256,
                        size_bytes, metadata_fields, metadata, options, side, sample_rate_hz,
                        row_count, warnings, created_at, updated_at, excluded, recorded_at)
SELECT id, horse_id, status, error, file_name, content_type, format, sha256,
       size_bytes, metadata_fields, metadata, options, side, sample_rate_hz,
       row_count, warnings, created_at, updated_at, excluded, recorded_at
FROM trials;

DROP TABLE trials;

ALTER TABLE trials_new RENAME TO trials;

CREATE INDEX trials_by_horse ON trials (horse_id, id);

INSERT INTO trial_uploads SELECT * FROM saved_trial_uploads;
INSERT INTO trial_results SELECT * FROM saved_trial_results;
INSERT INTO fits SELECT * FROM saved_fits;
INSERT INTO jobs SELECT * FROM saved_jobs;

DROP TABLE saved_trial_uploads;
DROP TABLE saved_trial_results;
DROP TABLE saved_fits;
DROP TABLE saved_jobs;

CREATE TABLE predictions_new (
    horse_id       TEXT NOT NULL PRIMARY KEY REFERENCES horses (id) ON DELETE CASCADE,
    source         TEXT NOT NULL CHECK (source IN ('fitted', 'measured_imu', 'breed_mass', 'breed_template')),
    prediction     TEXT NOT NULL,
    model_version  TEXT NOT NULL,
    updated_at     TEXT NOT NULL,
    -- what matching needs of the prediction, as compact JSON
    candidate      TEXT
) STRICT;

INSERT INTO predictions_new (horse_id, source, prediction, model_version, updated_at, candidate)
SELECT horse_id, source, prediction, model_version, updated_at, candidate FROM predictions;

DROP TABLE predictions;

ALTER TABLE predictions_new RENAME TO predictions;

CREATE TRIGGER predictions_insert_generation AFTER INSERT ON predictions BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
END;
CREATE TRIGGER predictions_update_generation AFTER UPDATE ON predictions BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
END;
CREATE TRIGGER predictions_delete_generation AFTER DELETE ON predictions BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
END;
-- The rebuilt table's rows are the same, but a node's cached candidates must not outlive
-- a schema change: move the counter once.
UPDATE generations SET value = value + 1 WHERE name = 'candidates';

-- The field analysis of a phone recording (model::imu::analyse), written with the job's
-- and the trial's `done` in one transaction (db::imu_results::store).
CREATE TABLE imu_results (
    trial_id             TEXT    NOT NULL PRIMARY KEY REFERENCES trials (id) ON DELETE CASCADE,
    model_version        TEXT    NOT NULL,
    -- the export it was read from: 'phyphox', 'sensor_logger', 'xsens_dot' or 'plain'
    source_format        TEXT    NOT NULL,
    -- the reference load of the profile, kg (12)
    load_kg              REAL    NOT NULL CHECK (load_kg > 0),
    stride_frequency_hz  REAL    NOT NULL,
    peak_n               REAL    NOT NULL,
    mean_n               REAL    NOT NULL,
    range_n              REAL    NOT NULL,
    dynamic_load_factor  REAL,
    strides              INTEGER NOT NULL CHECK (strides >= 1),
    -- model::imu::ImuProfile as JSON (the 101-point profile, its band, the metrics)
    profile              TEXT    NOT NULL,
    computed_at          TEXT    NOT NULL
) STRICT;
