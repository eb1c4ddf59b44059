-- Predictions recomputed per breed by a job of their own (issue 4), served cheaply.

-- The subject of a job that is not about one trial: for 'recompute_predictions', the
-- breed key whose horses' predictions are recomputed. At most one such job per subject
-- waits in the queue (the insert checks; see db::jobs::enqueue_recompute).
ALTER TABLE jobs ADD COLUMN subject TEXT;
CREATE INDEX jobs_by_subject ON jobs (kind, subject, status);

-- What matching needs of a horse's prediction, as compact JSON (the predicted numbers and
-- the symmetry), so that loading the candidates does not parse every full prediction.
ALTER TABLE predictions ADD COLUMN candidate TEXT;

-- The breed models of the stored population (GET /breeds), replaced by each recompute.
CREATE TABLE breed_models (
    breed_key   TEXT NOT NULL PRIMARY KEY,
    position    INTEGER NOT NULL,
    model       TEXT NOT NULL,
    updated_at  TEXT NOT NULL
) STRICT;

-- A counter that every change to what matching reads (horses, predictions) increments,
-- in the same transaction: a server holding the candidates in memory reloads them when
-- it moved, whichever process wrote.
CREATE TABLE generations (
    name   TEXT NOT NULL PRIMARY KEY,
    value  INTEGER NOT NULL
) STRICT;
INSERT INTO generations (name, value) VALUES ('candidates', 0);

CREATE TRIGGER horses_insert_generation AFTER INSERT ON horses BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
END;
CREATE TRIGGER horses_update_generation AFTER UPDATE ON horses BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
END;
CREATE TRIGGER horses_delete_generation AFTER DELETE ON horses BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
END;
CREATE TRIGGER predictions_insert_generation AFTER INSERT ON predictions BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
END;
CREATE TRIGGER predictions_update_generation AFTER UPDATE ON predictions BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
END;
CREATE TRIGGER predictions_delete_generation AFTER DELETE ON predictions BEGIN
    UPDATE generations SET value = value + 1 WHERE name = 'candidates';
END;
