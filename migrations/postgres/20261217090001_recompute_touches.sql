-- As migrations/sqlite/20261217090001_recompute_touches.sql: how many stores have counted
-- on a waiting recompute, so that a running recompute marks done only the waiting jobs that
-- no store touched after it read the population (docs/database.md, "Jobs").
ALTER TABLE jobs ADD COLUMN touches BIGINT NOT NULL DEFAULT 0;
