-- The service's tables (API.md): horses, their trials (raw upload kept apart), the results
-- and fitted coefficients of each trial, per-horse predictions (filled by the prediction
-- issue), and the persistent job queue.
--
-- Conventions: ids are UUID v7 text (time-ordered, so `ORDER BY id` is creation order and
-- the `after` cursor of list endpoints is an id); times are RFC 3339 UTC text with
-- millisecond precision written by the application (`db::now`), so they compare as text;
-- units are in the column names. STRICT tables: a wrong type is an error, not a coercion.

CREATE TABLE horses (
    id          TEXT    NOT NULL PRIMARY KEY,
    name        TEXT    NOT NULL,
    breed       TEXT    NOT NULL,
    -- model::reference::breed_key(breed): "Quarter Horse" -> quarter_horse
    breed_key   TEXT    NOT NULL,
    mass_kg     REAL    NOT NULL CHECK (mass_kg > 0),
    height_m    REAL,
    age_years   REAL,
    sex         TEXT,
    notes       TEXT,
    -- 1 for the demo set loaded into an empty database
    demo        INTEGER NOT NULL DEFAULT 0 CHECK (demo IN (0, 1)),
    created_at  TEXT    NOT NULL,
    updated_at  TEXT    NOT NULL
) STRICT;

CREATE INDEX horses_by_breed ON horses (breed_key, id);

CREATE TABLE trials (
    id              TEXT    NOT NULL PRIMARY KEY,
    horse_id        TEXT    NOT NULL REFERENCES horses (id) ON DELETE CASCADE,
    status          TEXT    NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed')),
    -- why the trial failed, in words (status 'failed'); the last transient error while retrying
    error           TEXT,
    file_name       TEXT,
    content_type    TEXT    NOT NULL,
    -- how the raw bytes are parsed: 'csv' or 'json'
    format          TEXT    NOT NULL CHECK (format IN ('csv', 'json')),
    sha256          TEXT    NOT NULL,
    size_bytes      INTEGER NOT NULL,
    -- the metadata fields as given (JSON object of strings): re-parsed with the raw bytes on reprocessing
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

CREATE INDEX trials_by_horse ON trials (horse_id, id);

-- The upload as received. Its own table so that reading a trial's columns never walks the
-- overflow pages of a blob of up to 32 MiB, whatever columns later migrations add.
CREATE TABLE trial_uploads (
    trial_id  TEXT NOT NULL PRIMARY KEY REFERENCES trials (id) ON DELETE CASCADE,
    raw       BLOB NOT NULL
) STRICT;

-- One row per processed trial: the figures queries filter on, and the full result.
CREATE TABLE trial_results (
    trial_id                TEXT    NOT NULL PRIMARY KEY REFERENCES trials (id) ON DELETE CASCADE,
    model_version           TEXT    NOT NULL,
    model                   TEXT    NOT NULL,
    side                    TEXT    NOT NULL,
    body_mass_kg            REAL    NOT NULL,
    load_kg                 REAL    NOT NULL,
    stride_time_s           REAL    NOT NULL,
    stride_frequency_hz     REAL    NOT NULL,
    stride_estimated        INTEGER NOT NULL,
    hind_phase              REAL    NOT NULL,
    fore_top_force_peak_n   REAL,
    hip_force_peak_n        REAL,
    fore_grf_z_peak_n       REAL    NOT NULL,
    hind_grf_z_peak_n       REAL    NOT NULL,
    back_force_peak_n       REAL    NOT NULL,
    back_force_min_n        REAL    NOT NULL,
    back_force_mean_n       REAL    NOT NULL,
    back_force_range_n      REAL    NOT NULL,
    dynamic_load_factor     REAL,
    back_force_peaks        INTEGER NOT NULL,
    -- 'fit', 'given' or 'thesis_mean'
    coefficients_source     TEXT    NOT NULL,
    fit_r                   REAL,
    fit_rmse_n              REAL,
    fit_thesis_acceptance   INTEGER,
    -- pipeline::TrialResult as JSON without its series, and the series (pipeline::Series)
    -- apart, so that reading a trial does not parse the per-sample arrays
    summary                 TEXT    NOT NULL,
    series                  TEXT    NOT NULL,
    computed_at             TEXT    NOT NULL
) STRICT;

-- The fitted back-model coefficients of a trial with back sensors (N/m, N·s/m), with
-- standard errors (NULL for a coefficient on a bound or not determined).
CREATE TABLE fits (
    trial_id          TEXT    NOT NULL PRIMARY KEY REFERENCES trials (id) ON DELETE CASCADE,
    ks1 REAL NOT NULL, bs1 REAL NOT NULL, kh1 REAL NOT NULL, bh1 REAL NOT NULL,
    ks2 REAL NOT NULL, bs2 REAL NOT NULL, kh2 REAL NOT NULL, bh2 REAL NOT NULL,
    ks1_se REAL, bs1_se REAL, kh1_se REAL, bh1_se REAL,
    ks2_se REAL, bs2_se REAL, kh2_se REAL, bh2_se REAL,
    r                 REAL    NOT NULL,
    p_value           REAL    NOT NULL,
    rmse_n            REAL    NOT NULL,
    peak_error_n      REAL    NOT NULL,
    sse_n2            REAL    NOT NULL,
    peaks_measured    INTEGER NOT NULL,
    peaks_simulated   INTEGER NOT NULL,
    thesis_acceptance INTEGER NOT NULL,
    -- JSON array of coefficient names
    at_bound          TEXT    NOT NULL,
    model_version     TEXT    NOT NULL,
    created_at        TEXT    NOT NULL
) STRICT;

-- A horse's predicted back-force profile (API.md, "Predictions"); written by the
-- prediction recompute of a later issue.
CREATE TABLE predictions (
    horse_id       TEXT NOT NULL PRIMARY KEY REFERENCES horses (id) ON DELETE CASCADE,
    source         TEXT NOT NULL CHECK (source IN ('fitted', 'breed_mass', 'breed_template')),
    prediction     TEXT NOT NULL,
    model_version  TEXT NOT NULL,
    updated_at     TEXT NOT NULL
) STRICT;

-- The persistent job queue. A worker claims the oldest runnable job with one
-- `UPDATE ... WHERE id = (SELECT ... LIMIT 1) RETURNING ...`.
CREATE TABLE jobs (
    id            TEXT    NOT NULL PRIMARY KEY,
    -- 'process_trial' (more kinds later; no CHECK so that adding one needs no table rebuild)
    kind          TEXT    NOT NULL,
    trial_id      TEXT    REFERENCES trials (id) ON DELETE CASCADE,
    status        TEXT    NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed')),
    progress      REAL    NOT NULL DEFAULT 0 CHECK (progress >= 0 AND progress <= 1),
    attempts      INTEGER NOT NULL DEFAULT 0,
    max_attempts  INTEGER NOT NULL CHECK (max_attempts >= 1),
    error         TEXT,
    -- not claimed before this time (retry backoff)
    run_after     TEXT    NOT NULL,
    created_at    TEXT    NOT NULL,
    started_at    TEXT,
    finished_at   TEXT,
    -- the server instance running it, and when it last reported
    claimed_by    TEXT,
    heartbeat_at  TEXT
) STRICT;

CREATE INDEX jobs_runnable ON jobs (status, run_after, id);
CREATE INDEX jobs_by_trial ON jobs (trial_id);
