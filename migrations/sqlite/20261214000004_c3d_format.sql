-- C3D uploads (issue 7): `trials.format` may be 'c3d'.
--
-- SQLite cannot alter a CHECK constraint, so `trials` is rebuilt (SQLite's 12-step
-- procedure, https://www.sqlite.org/lang_altertable.html#otheralter), keeping every row.
-- sqlx runs this file inside a transaction (sqlx-sqlite 0.8 ignores `-- no-transaction`),
-- where `PRAGMA foreign_keys = OFF` is a no-op. With foreign keys ON, DROP TABLE trials
-- runs an implicit DELETE whose ON DELETE CASCADE empties the tables that refer to trials
-- (trial_uploads, trial_results, fits, jobs). So their rows are set aside in temporary
-- tables first and put back once the new trials table (same ids) is in place;
-- `defer_foreign_keys` lets the intermediate states pass, and the whole is one transaction.
--
-- What refers to trials (migrations/20250101000000_initial.sql and later): the foreign
-- keys of trial_uploads, trial_results, fits and jobs (by name, so they follow the rebuilt
-- table), the index trials_by_horse (recreated below) and the UNIQUE (horse_id, sha256)
-- constraint (part of the table). No trigger or view names trials.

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
    -- how the raw bytes are parsed: 'csv', 'json' or 'c3d'
    format          TEXT    NOT NULL CHECK (format IN ('csv', 'json', 'c3d')),
    sha256          TEXT    NOT NULL,
    size_bytes      INTEGER NOT NULL,
    -- the metadata fields as given (JSON object of strings): re-parsed with the raw bytes on
    -- reprocessing (for C3D also the options `axes` and `travel`)
    metadata_fields TEXT    NOT NULL,
    -- the parsed metadata, defaults applied (JSON, ingest::Metadata)
    metadata        TEXT    NOT NULL,
    -- request options that are not metadata (JSON: marker_map, model)
    options         TEXT    NOT NULL,
    side            TEXT    NOT NULL,
    sample_rate_hz  REAL    NOT NULL,
    row_count       INTEGER NOT NULL,
    -- warnings found at upload (JSON array of strings)
    warnings        TEXT    NOT NULL,
    created_at      TEXT    NOT NULL,
    updated_at      TEXT    NOT NULL,
    -- the same bytes uploaded twice for one horse are the same trial
    UNIQUE (horse_id, sha256)
) STRICT;

INSERT INTO trials_new (id, horse_id, status, error, file_name, content_type, format, sha256,
                        size_bytes, metadata_fields, metadata, options, side, sample_rate_hz,
                        row_count, warnings, created_at, updated_at)
SELECT id, horse_id, status, error, file_name, content_type, format, sha256,
       size_bytes, metadata_fields, metadata, options, side, sample_rate_hz,
       row_count, warnings, created_at, updated_at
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
