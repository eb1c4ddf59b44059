-- horseback on PostgreSQL: the schema that migrations/sqlite/ reaches, in one step (no
-- PostgreSQL registry existed before it). Same tables, columns, keys, checks and meaning;
-- the types are those the SQLite STRICT tables hold, spelled for PostgreSQL:
--   TEXT -> TEXT; REAL -> DOUBLE PRECISION (REAL would be 4 bytes here); INTEGER -> BIGINT;
--   BLOB -> BYTEA. Flags stay integers 0/1 with a CHECK (as on SQLite), so that one Rust
--   type reads them from both backends (docs/database.md).
-- Every text column collates "C" (byte order, as SQLite compares): ids, timestamps and
-- names sort the same on both backends, whatever the server's locale.
-- Timestamps are RFC 3339 text with milliseconds, written by db::now, as on SQLite: text
-- order is time order.
-- A later schema change gets a migration in both folders, with the same meaning.

-- SQLite's instr(haystack, needle), used by the name searches: 1-based position or 0.
CREATE FUNCTION instr(haystack TEXT, needle TEXT) RETURNS BIGINT
    LANGUAGE SQL IMMUTABLE STRICT PARALLEL SAFE
    RETURN strpos(haystack, needle);

CREATE TABLE horses (
    id          TEXT COLLATE "C"             NOT NULL PRIMARY KEY,
    name        TEXT COLLATE "C"             NOT NULL,
    breed       TEXT COLLATE "C"             NOT NULL,
    -- model::reference::breed_key(breed): "Quarter Horse" -> quarter_horse
    breed_key   TEXT COLLATE "C"             NOT NULL,
    mass_kg     DOUBLE PRECISION NOT NULL CHECK (mass_kg > 0),
    height_m    DOUBLE PRECISION,
    age_years   DOUBLE PRECISION,
    sex         TEXT COLLATE "C",
    notes       TEXT COLLATE "C",
    -- 1 for the demo set loaded into an empty database
    demo        BIGINT           NOT NULL DEFAULT 0 CHECK (demo IN (0, 1)),
    created_at  TEXT COLLATE "C"             NOT NULL,
    updated_at  TEXT COLLATE "C"             NOT NULL
);

CREATE INDEX horses_by_breed ON horses (breed_key, id);

CREATE TABLE trials (
    id              TEXT COLLATE "C"             NOT NULL PRIMARY KEY,
    horse_id        TEXT COLLATE "C"             NOT NULL REFERENCES horses (id) ON DELETE CASCADE,
    status          TEXT COLLATE "C"             NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed')),
    -- why the trial failed, in words (status 'failed'); the last transient error while retrying
    error           TEXT COLLATE "C",
    file_name       TEXT COLLATE "C",
    content_type    TEXT COLLATE "C"             NOT NULL,
    -- how the raw bytes are parsed: 'csv', 'json' or 'c3d'
    format          TEXT COLLATE "C"             NOT NULL CHECK (format IN ('csv', 'json', 'c3d')),
    sha256          TEXT COLLATE "C"             NOT NULL,
    size_bytes      BIGINT           NOT NULL,
    -- the metadata fields as given (JSON object of strings): re-parsed with the raw bytes on
    -- reprocessing (for C3D also the options `axes` and `travel`)
    metadata_fields TEXT COLLATE "C"             NOT NULL,
    -- the parsed metadata, defaults applied (JSON, ingest::Metadata)
    metadata        TEXT COLLATE "C"             NOT NULL,
    -- request options that are not metadata (JSON: marker_map, model)
    options         TEXT COLLATE "C"             NOT NULL,
    side            TEXT COLLATE "C"             NOT NULL,
    sample_rate_hz  DOUBLE PRECISION NOT NULL,
    row_count       BIGINT           NOT NULL,
    -- warnings found at upload (JSON array of strings)
    warnings        TEXT COLLATE "C"             NOT NULL,
    created_at      TEXT COLLATE "C"             NOT NULL,
    updated_at      TEXT COLLATE "C"             NOT NULL,
    excluded        BIGINT           NOT NULL DEFAULT 0 CHECK (excluded IN (0, 1)),
    recorded_at     TEXT COLLATE "C",
    -- the same bytes uploaded twice for one horse are the same trial
    UNIQUE (horse_id, sha256)
);

CREATE INDEX trials_by_horse ON trials (horse_id, id);

CREATE TABLE trial_uploads (
    trial_id  TEXT COLLATE "C"  NOT NULL PRIMARY KEY REFERENCES trials (id) ON DELETE CASCADE,
    raw       BYTEA NOT NULL
);

CREATE TABLE trial_results (
    trial_id                TEXT COLLATE "C"             NOT NULL PRIMARY KEY REFERENCES trials (id) ON DELETE CASCADE,
    model_version           TEXT COLLATE "C"             NOT NULL,
    model                   TEXT COLLATE "C"             NOT NULL,
    side                    TEXT COLLATE "C"             NOT NULL,
    body_mass_kg            DOUBLE PRECISION NOT NULL,
    load_kg                 DOUBLE PRECISION NOT NULL,
    stride_time_s           DOUBLE PRECISION NOT NULL,
    stride_frequency_hz     DOUBLE PRECISION NOT NULL,
    stride_estimated        BIGINT           NOT NULL,
    hind_phase              DOUBLE PRECISION NOT NULL,
    fore_top_force_peak_n   DOUBLE PRECISION,
    hip_force_peak_n        DOUBLE PRECISION,
    fore_grf_z_peak_n       DOUBLE PRECISION NOT NULL,
    hind_grf_z_peak_n       DOUBLE PRECISION NOT NULL,
    back_force_peak_n       DOUBLE PRECISION NOT NULL,
    back_force_min_n        DOUBLE PRECISION NOT NULL,
    back_force_mean_n       DOUBLE PRECISION NOT NULL,
    back_force_range_n      DOUBLE PRECISION NOT NULL,
    dynamic_load_factor     DOUBLE PRECISION,
    back_force_peaks        BIGINT           NOT NULL,
    -- 'fit', 'given' or 'thesis_mean'
    coefficients_source     TEXT COLLATE "C"             NOT NULL,
    fit_r                   DOUBLE PRECISION,
    fit_rmse_n              DOUBLE PRECISION,
    fit_thesis_acceptance   BIGINT,
    -- pipeline::TrialResult as JSON without its series, and the series (pipeline::Series)
    -- apart, so that reading a trial does not parse the per-sample arrays
    summary                 TEXT COLLATE "C"             NOT NULL,
    series                  TEXT COLLATE "C"             NOT NULL,
    computed_at             TEXT COLLATE "C"             NOT NULL,
    -- model::prediction::TrialSummary as JSON (what a prediction needs of the trial)
    prediction_input        TEXT COLLATE "C"
);

CREATE TABLE fits (
    trial_id          TEXT COLLATE "C"             NOT NULL PRIMARY KEY REFERENCES trials (id) ON DELETE CASCADE,
    ks1 DOUBLE PRECISION NOT NULL, bs1 DOUBLE PRECISION NOT NULL,
    kh1 DOUBLE PRECISION NOT NULL, bh1 DOUBLE PRECISION NOT NULL,
    ks2 DOUBLE PRECISION NOT NULL, bs2 DOUBLE PRECISION NOT NULL,
    kh2 DOUBLE PRECISION NOT NULL, bh2 DOUBLE PRECISION NOT NULL,
    ks1_se DOUBLE PRECISION, bs1_se DOUBLE PRECISION, kh1_se DOUBLE PRECISION, bh1_se DOUBLE PRECISION,
    ks2_se DOUBLE PRECISION, bs2_se DOUBLE PRECISION, kh2_se DOUBLE PRECISION, bh2_se DOUBLE PRECISION,
    r                 DOUBLE PRECISION NOT NULL,
    p_value           DOUBLE PRECISION NOT NULL,
    rmse_n            DOUBLE PRECISION NOT NULL,
    peak_error_n      DOUBLE PRECISION NOT NULL,
    sse_n2            DOUBLE PRECISION NOT NULL,
    peaks_measured    BIGINT           NOT NULL,
    peaks_simulated   BIGINT           NOT NULL,
    thesis_acceptance BIGINT           NOT NULL,
    -- JSON array of coefficient names
    at_bound          TEXT COLLATE "C"             NOT NULL,
    model_version     TEXT COLLATE "C"             NOT NULL,
    created_at        TEXT COLLATE "C"             NOT NULL
);

CREATE TABLE predictions (
    horse_id       TEXT COLLATE "C" NOT NULL PRIMARY KEY REFERENCES horses (id) ON DELETE CASCADE,
    source         TEXT COLLATE "C" NOT NULL CHECK (source IN ('fitted', 'breed_mass', 'breed_template')),
    prediction     TEXT COLLATE "C" NOT NULL,
    model_version  TEXT COLLATE "C" NOT NULL,
    updated_at     TEXT COLLATE "C" NOT NULL,
    -- what matching needs of the prediction, as compact JSON
    candidate      TEXT COLLATE "C"
);

CREATE TABLE jobs (
    id            TEXT COLLATE "C"             NOT NULL PRIMARY KEY,
    -- 'process_trial', 'recompute_predictions' (no CHECK, as on SQLite)
    kind          TEXT COLLATE "C"             NOT NULL,
    trial_id      TEXT COLLATE "C"             REFERENCES trials (id) ON DELETE CASCADE,
    status        TEXT COLLATE "C"             NOT NULL CHECK (status IN ('queued', 'running', 'done', 'failed')),
    progress      DOUBLE PRECISION NOT NULL DEFAULT 0 CHECK (progress >= 0 AND progress <= 1),
    attempts      BIGINT           NOT NULL DEFAULT 0,
    max_attempts  BIGINT           NOT NULL CHECK (max_attempts >= 1),
    error         TEXT COLLATE "C",
    -- not claimed before this time (retry backoff)
    run_after     TEXT COLLATE "C"             NOT NULL,
    created_at    TEXT COLLATE "C"             NOT NULL,
    started_at    TEXT COLLATE "C",
    finished_at   TEXT COLLATE "C",
    -- the server instance running it, and when it last reported (its lease)
    claimed_by    TEXT COLLATE "C",
    heartbeat_at  TEXT COLLATE "C",
    -- a recompute job's breed key
    subject       TEXT COLLATE "C"
);

CREATE INDEX jobs_runnable ON jobs (status, run_after, id);
CREATE INDEX jobs_by_trial ON jobs (trial_id);
CREATE INDEX jobs_by_subject ON jobs (kind, subject, status);

CREATE TABLE tokens (
    id            TEXT COLLATE "C" NOT NULL PRIMARY KEY,
    -- chosen by whoever made it ("ci", "front desk"); unique among tokens not revoked
    name          TEXT COLLATE "C" NOT NULL,
    role          TEXT COLLATE "C" NOT NULL CHECK (role IN ('viewer', 'editor', 'admin')),
    -- hex SHA-256 of the token's text
    token_hash    TEXT COLLATE "C" NOT NULL UNIQUE,
    created_at    TEXT COLLATE "C" NOT NULL,
    -- set when revoked; a revoked token and its sessions no longer sign anyone in
    revoked_at    TEXT COLLATE "C",
    last_used_at  TEXT COLLATE "C"
);

CREATE UNIQUE INDEX tokens_active_name ON tokens (name) WHERE revoked_at IS NULL;

CREATE TABLE sessions (
    -- hex SHA-256 of the session id the cookie carries
    id_hash     TEXT COLLATE "C" NOT NULL PRIMARY KEY,
    token_id    TEXT COLLATE "C" NOT NULL REFERENCES tokens (id) ON DELETE CASCADE,
    created_at  TEXT COLLATE "C" NOT NULL,
    expires_at  TEXT COLLATE "C" NOT NULL
);

CREATE INDEX sessions_by_token ON sessions (token_id);
CREATE INDEX sessions_by_expiry ON sessions (expires_at);

CREATE TABLE breed_models (
    breed_key   TEXT COLLATE "C"   NOT NULL PRIMARY KEY,
    position    BIGINT NOT NULL,
    model       TEXT COLLATE "C"   NOT NULL,
    updated_at  TEXT COLLATE "C"   NOT NULL
);

-- The counter that moves with every change to horses or predictions, so that every node
-- reloads its in-memory match candidates (db::predictions::CandidateCache).
CREATE TABLE generations (
    name   TEXT COLLATE "C"   NOT NULL PRIMARY KEY,
    value  BIGINT NOT NULL
);

INSERT INTO generations (name, value) VALUES ('candidates', 0);

CREATE FUNCTION bump_candidates_generation() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
    RETURN NULL;
END;
$$;

-- Once per statement (SQLite's triggers run per row; the counter only has to move).
CREATE TRIGGER horses_generation AFTER INSERT OR UPDATE OR DELETE ON horses
    FOR EACH STATEMENT EXECUTE FUNCTION bump_candidates_generation();
CREATE TRIGGER predictions_generation AFTER INSERT OR UPDATE OR DELETE ON predictions
    FOR EACH STATEMENT EXECUTE FUNCTION bump_candidates_generation();

CREATE TABLE riders (
    id          TEXT COLLATE "C"             NOT NULL PRIMARY KEY,
    -- a pseudonym or initials, trimmed; NULL when the centre gave none
    name        TEXT COLLATE "C"             CHECK (name IS NULL OR length(name) BETWEEN 1 AND 60),
    mass_kg     DOUBLE PRECISION NOT NULL CHECK (mass_kg > 0 AND mass_kg <= 250),
    height_m    DOUBLE PRECISION CHECK (height_m IS NULL OR (height_m > 0 AND height_m <= 2.5)),
    -- the `needs` object of POST /matches (requests::matching::Needs as JSON); {} for none.
    -- Text that is not JSON fails the cast (an error, as the check is on SQLite).
    needs       TEXT COLLATE "C"             NOT NULL DEFAULT '{}' CHECK (jsonb_typeof(needs::jsonb) = 'object'),
    created_at  TEXT COLLATE "C"             NOT NULL,
    updated_at  TEXT COLLATE "C"             NOT NULL
);

CREATE TABLE saved_matches (
    id             TEXT COLLATE "C" NOT NULL PRIMARY KEY,
    rider_id       TEXT COLLATE "C" NOT NULL REFERENCES riders (id) ON DELETE CASCADE,
    request        TEXT COLLATE "C" NOT NULL CHECK (request::jsonb IS NOT NULL),
    answer         TEXT COLLATE "C" NOT NULL CHECK (answer::jsonb IS NOT NULL),
    model_version  TEXT COLLATE "C" NOT NULL,
    created_at     TEXT COLLATE "C" NOT NULL
);

CREATE INDEX saved_matches_by_rider ON saved_matches (rider_id, id);

CREATE TABLE rider_sessions (
    id          TEXT COLLATE "C"   NOT NULL PRIMARY KEY,
    rider_id    TEXT COLLATE "C"   NOT NULL REFERENCES riders (id) ON DELETE CASCADE,
    horse_id    TEXT COLLATE "C"   REFERENCES horses (id) ON DELETE SET NULL,
    horse_name  TEXT COLLATE "C"   NOT NULL,
    -- the day of the session, exactly YYYY-MM-DD and a real calendar date (2026-02-31 is
    -- refused: to_date raises for it)
    date        TEXT COLLATE "C"   NOT NULL CHECK (date ~ '^[0-9]{4}-[0-9]{2}-[0-9]{2}$'
                                       AND to_char(to_date(date, 'YYYY-MM-DD'), 'YYYY-MM-DD') = date),
    minutes     BIGINT NOT NULL CHECK (minutes BETWEEN 1 AND 600),
    -- 1 (went badly) to 5 (went very well)
    outcome     BIGINT NOT NULL CHECK (outcome BETWEEN 1 AND 5),
    -- "too much movement", "settled"
    note        TEXT COLLATE "C"   CHECK (note IS NULL OR length(note) BETWEEN 1 AND 500),
    created_at  TEXT COLLATE "C"   NOT NULL
);

CREATE INDEX rider_sessions_by_rider ON rider_sessions (rider_id, id);
CREATE INDEX rider_sessions_by_horse ON rider_sessions (horse_id, date);

CREATE TABLE horse_changes (
    id          TEXT COLLATE "C"             NOT NULL PRIMARY KEY,
    horse_id    TEXT COLLATE "C"             NOT NULL REFERENCES horses (id) ON DELETE CASCADE,
    changed_at  TEXT COLLATE "C"             NOT NULL,
    mass_kg     DOUBLE PRECISION NOT NULL CHECK (mass_kg > 0),
    height_m    DOUBLE PRECISION
);

CREATE INDEX horse_changes_by_horse ON horse_changes (horse_id, changed_at, id);
