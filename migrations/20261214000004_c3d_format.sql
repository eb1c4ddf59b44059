-- no-transaction
-- C3D uploads (issue 7): `trials.format` may be 'c3d'.
--
-- SQLite cannot alter a CHECK constraint, so `trials` is rebuilt with SQLite's 12-step
-- procedure (https://www.sqlite.org/lang_altertable.html#otheralter), keeping every row.
-- Foreign keys must be OFF while the old table is dropped: with them ON, DROP TABLE runs an
-- implicit DELETE whose ON DELETE CASCADE would empty trial_uploads, trial_results, fits and
-- jobs. `PRAGMA foreign_keys` is a no-op inside a transaction, hence `-- no-transaction`
-- above (sqlx then runs this file as it stands) and the explicit BEGIN … COMMIT below, so
-- that the rebuild is still all or nothing. `foreign_key_check` before COMMIT would list
-- any row the copy orphaned (none can be: the ids are copied unchanged).
--
-- What refers to trials (migrations/20250101000000_initial.sql and later): the foreign
-- keys of trial_uploads, trial_results, fits and jobs (by name, so they follow the
-- rebuilt table), the index trials_by_horse (recreated below) and the UNIQUE (horse_id,
-- sha256) constraint (part of the table). No trigger or view names trials.

PRAGMA foreign_keys = OFF;

BEGIN IMMEDIATE;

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

PRAGMA foreign_key_check;

COMMIT;

PRAGMA foreign_keys = ON;
