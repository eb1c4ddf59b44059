-- PostgreSQL only (storage, not schema: SQLite stores these columns as they are). The large
-- values (an upload's raw bytes, about 130 KB; a result's series, about 185 KB; a phone
-- profile) are compressed with lz4 instead of PostgreSQL's default pglz. Measured on
-- 1,000 uploads' raw bytes and series: pglz 14.1 s of the server's CPU, lz4 2.0 s, at
-- nearly the same size (docs/PERFORMANCE.md, "PostgreSQL's compression"). Values stored
-- before keep pglz; both read back alike. A server built without lz4 (or older than 14)
-- keeps pglz and says so in a notice.
DO $$
BEGIN
    EXECUTE 'ALTER TABLE trial_uploads ALTER COLUMN raw SET COMPRESSION lz4';
    EXECUTE 'ALTER TABLE trial_results ALTER COLUMN series SET COMPRESSION lz4, ALTER COLUMN summary SET COMPRESSION lz4';
    EXECUTE 'ALTER TABLE imu_results ALTER COLUMN profile SET COMPRESSION lz4';
EXCEPTION WHEN feature_not_supported OR syntax_error THEN
    RAISE NOTICE 'lz4 compression is not available on this server (%); large values keep pglz', SQLERRM;
END
$$;
