-- Centre records (issue 13): riders and their needs, saved matches, therapy sessions with
-- their outcomes, each horse's history of mass and height, and two trial columns (excluded
-- from predictions; a normalised recording time).
--
-- Conventions as in 20250101000000_initial.sql: UUID v7 text ids, `*_at` RFC 3339 UTC text
-- with milliseconds written by `db::now`, units in the column names, STRICT tables.
--
-- Personal data kept small: a rider is a pseudonym or initials (or nothing), a mass, an
-- optional height and the therapy needs. There is no diagnosis field. Deleting a rider
-- deletes their sessions and saved matches (ON DELETE CASCADE), with no soft delete.
-- (`sessions` is taken by the web sign-in sessions of 20261214000002_auth.sql, hence
-- `rider_sessions`.)

CREATE TABLE riders (
    id          TEXT NOT NULL PRIMARY KEY,
    -- a pseudonym or initials, trimmed; NULL when the centre gave none
    name        TEXT CHECK (name IS NULL OR length(name) BETWEEN 1 AND 60),
    mass_kg     REAL NOT NULL CHECK (mass_kg > 0 AND mass_kg <= 250),
    height_m    REAL CHECK (height_m IS NULL OR (height_m > 0 AND height_m <= 2.5)),
    -- the `needs` object of POST /matches (requests::matching::Needs as JSON); {} for none
    needs       TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(needs) AND json_type(needs) = 'object'),
    created_at  TEXT NOT NULL,
    updated_at  TEXT NOT NULL
) STRICT;

-- A match saved for a rider: the request and the answer as JSON text, byte for byte as they
-- were sent and answered, so that it reads later exactly as it was then.
CREATE TABLE saved_matches (
    id             TEXT NOT NULL PRIMARY KEY,
    rider_id       TEXT NOT NULL REFERENCES riders (id) ON DELETE CASCADE,
    request        TEXT NOT NULL CHECK (json_valid(request)),
    answer         TEXT NOT NULL CHECK (json_valid(answer)),
    model_version  TEXT NOT NULL,
    created_at     TEXT NOT NULL
) STRICT;

CREATE INDEX saved_matches_by_rider ON saved_matches (rider_id, id);

-- A therapy session: which horse a rider rode, on which day, for how long, and how it went.
--
-- Deleting a horse keeps the sessions (they are the rider's history): `horse_id` becomes
-- NULL and `horse_name` (the horse's name when the session was recorded) still says which
-- horse it was. While the horse exists, readers show its current name.
CREATE TABLE rider_sessions (
    id          TEXT    NOT NULL PRIMARY KEY,
    rider_id    TEXT    NOT NULL REFERENCES riders (id) ON DELETE CASCADE,
    horse_id    TEXT    REFERENCES horses (id) ON DELETE SET NULL,
    horse_name  TEXT    NOT NULL,
    -- the day of the session, YYYY-MM-DD. date(…, '+0 days') is NULL for what is not a date
    -- and moves 2026-02-31 to March (without a modifier SQLite before 3.42 keeps it), so only
    -- a real calendar date in exactly this form equals it
    date        TEXT    NOT NULL CHECK (date(date, '+0 days') IS date),
    minutes     INTEGER NOT NULL CHECK (minutes BETWEEN 1 AND 600),
    -- 1 (went badly) to 5 (went very well)
    outcome     INTEGER NOT NULL CHECK (outcome BETWEEN 1 AND 5),
    -- "too much movement", "settled"
    note        TEXT    CHECK (note IS NULL OR length(note) BETWEEN 1 AND 500),
    created_at  TEXT    NOT NULL
) STRICT;

CREATE INDEX rider_sessions_by_rider ON rider_sessions (rider_id, id);
CREATE INDEX rider_sessions_by_horse ON rider_sessions (horse_id, date);

-- A horse's mass and height over time: one row when the horse is created and one each time
-- an update changes its mass or height, holding the values from then on.
CREATE TABLE horse_changes (
    id          TEXT NOT NULL PRIMARY KEY,
    horse_id    TEXT NOT NULL REFERENCES horses (id) ON DELETE CASCADE,
    changed_at  TEXT NOT NULL,
    mass_kg     REAL NOT NULL CHECK (mass_kg > 0),
    height_m    REAL
) STRICT;

CREATE INDEX horse_changes_by_horse ON horse_changes (horse_id, changed_at, id);

-- The horses stored before this migration get their creation row from their current values.
-- Its id is the horse's own (a UUID v7 of the horse's creation, so unique and in time order);
-- rows written by the application get fresh ones.
INSERT INTO horse_changes (id, horse_id, changed_at, mass_kg, height_m)
SELECT id, id, created_at, mass_kg, height_m FROM horses;

-- A trial a person excluded from predictions (it stays listed, with its results).
ALTER TABLE trials ADD COLUMN excluded INTEGER NOT NULL DEFAULT 0 CHECK (excluded IN (0, 1));

-- When the trial was recorded, normalised by ingest::metadata (ISO 8601: `2026-12-16`, a
-- local time without offset `2026-12-16T09:30:00`, or UTC `2026-12-16T08:30:00Z`); the same
-- text as `metadata`'s `recorded_at` for uploads from now on. Before this migration
-- `recorded_at` was free text: those rows keep it in `metadata` and `metadata_fields`, and
-- get this column only when their text already was a real date in the form YYYY-MM-DD.
ALTER TABLE trials ADD COLUMN recorded_at TEXT;

-- (CASE, because AND does not promise to skip json_type on text that is not JSON.)
UPDATE trials
SET recorded_at = json_extract(metadata, '$.recorded_at')
WHERE CASE WHEN json_valid(metadata)
           THEN json_type(metadata, '$.recorded_at') = 'text'
                AND date(json_extract(metadata, '$.recorded_at'), '+0 days') IS json_extract(metadata, '$.recorded_at')
           ELSE 0 END;
