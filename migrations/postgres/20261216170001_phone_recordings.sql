-- Phone recordings (issue 15, docs/model.md#field-measurement), as
-- migrations/sqlite/20261216170001_phone_recordings.sql: `trials.format` may be 'imu',
-- `predictions.source` may be 'measured_imu', and the field analysis of a recording is
-- stored in `imu_results`. PostgreSQL alters the CHECKs in place.

ALTER TABLE trials DROP CONSTRAINT trials_format_check;
ALTER TABLE trials ADD CONSTRAINT trials_format_check
    CHECK (format IN ('csv', 'json', 'c3d', 'imu'));
COMMENT ON COLUMN trials.side IS '''left'' or ''right'' for a lab trial; ''none'' for a phone recording';

ALTER TABLE predictions DROP CONSTRAINT predictions_source_check;
ALTER TABLE predictions ADD CONSTRAINT predictions_source_check
    CHECK (source IN ('fitted', 'measured_imu', 'breed_mass', 'breed_template'));

CREATE TABLE imu_results (
    trial_id             TEXT COLLATE "C"  NOT NULL PRIMARY KEY REFERENCES trials (id) ON DELETE CASCADE,
    model_version        TEXT COLLATE "C"  NOT NULL,
    -- the export it was read from: 'phyphox', 'sensor_logger', 'xsens_dot' or 'plain'
    source_format        TEXT COLLATE "C"  NOT NULL,
    -- the reference load of the profile, kg (12)
    load_kg              DOUBLE PRECISION NOT NULL CHECK (load_kg > 0),
    stride_frequency_hz  DOUBLE PRECISION NOT NULL,
    peak_n               DOUBLE PRECISION NOT NULL,
    mean_n               DOUBLE PRECISION NOT NULL,
    range_n              DOUBLE PRECISION NOT NULL,
    dynamic_load_factor  DOUBLE PRECISION,
    strides              BIGINT           NOT NULL CHECK (strides >= 1),
    -- model::imu::ImuProfile as JSON (the 101-point profile, its band, the metrics)
    profile              TEXT COLLATE "C"  NOT NULL,
    computed_at          TEXT COLLATE "C"  NOT NULL
);
