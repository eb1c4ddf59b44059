-- How many stores have counted on a waiting recompute (`db::jobs::enqueue_recompute_in`
-- adds one each time it finds the breed's recompute already queued and queues none).
--
-- A running recompute covers the recomputes it found waiting before it read the population,
-- and marks them done at its end (`db::jobs::finish_covered`). A store that commits between
-- that read and that mark, and counted on one of them, is in no recompute; the mark
-- therefore only takes a waiting job whose count is still the one the recompute read, and a
-- job touched meanwhile runs as usual (docs/database.md, "Jobs").
ALTER TABLE jobs ADD COLUMN touches INTEGER NOT NULL DEFAULT 0;
