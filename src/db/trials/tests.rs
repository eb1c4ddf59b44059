//! The unit tests of [`super`] (`trials.rs`).

use super::*;
use crate::db::riders::fixtures::{before_centre_records, bella, count, memory};
use crate::db::{horses, predictions};
use crate::model::prediction::TrialSummary;

fn upload(horse_id: &HorseId, bytes: &str, recorded_at: Option<&str>) -> NewTrial {
    let mut fields = BTreeMap::from([("side".to_string(), "left".to_string())]);
    let mut metadata = serde_json::json!({"side": "left", "recorded_at": null});
    if let Some(at) = recorded_at {
        fields.insert("recorded_at".to_string(), at.to_string());
        metadata["recorded_at"] = at.into();
    }
    NewTrial {
        horse_id: *horse_id,
        file_name: None,
        content_type: "text/csv".to_string(),
        format: Format::Csv,
        sha256: bytes.to_string(),
        raw: bytes::Bytes::copy_from_slice(bytes.as_bytes()),
        metadata_fields: fields,
        metadata,
        options: serde_json::json!({}),
        side: Some(Side::Left),
        sample_rate_hz: 200.0,
        row_count: 10,
        warnings: Vec::new(),
    }
}

async fn stored(pool: &Pool, trial: &NewTrial) -> TrialId {
    match insert_with_job(pool, trial, 3, 100).await.expect("insert") {
        Stored::Created { trial_id, .. } => trial_id,
        other => panic!("not stored: {other:?}"),
    }
}

/// Mark a trial processed, with the prediction input a recompute reads.
async fn processed(pool: &Pool, trial_id: &TrialId) {
    let input = TrialSummary {
        trial_id: trial_id.to_string(),
        side: crate::model::Side::Left,
        stride_time_s: 1.2,
        fs_hz: 200.0,
        fore_top_force_n: None,
        hip_force_n: None,
        fore_grf_z_peak_n: 5000.0,
        hind_grf_z_peak_n: 4000.0,
        fit: None,
        fit_r: None,
        load_kg: 12.0,
        model_version: "2".to_string(),
    };
    sqlx::query("UPDATE trials SET status = 'done' WHERE id = $1")
        .bind(trial_id)
        .execute(pool)
        .await
        .expect("done");
    sqlx::query(
        "INSERT INTO trial_results (trial_id, model_version, model, side, body_mass_kg, load_kg, stride_time_s,
            stride_frequency_hz, stride_estimated, hind_phase, fore_grf_z_peak_n, hind_grf_z_peak_n, back_force_peak_n,
            back_force_min_n, back_force_mean_n, back_force_range_n, back_force_peaks, coefficients_source, summary,
            series, computed_at, prediction_input)
         VALUES ($1, '2', 'full', 'left', 510, 12, 1.2, 0.83, 0, 0.5, 5000, 4000, 200, 100, 150, 100, 2, 'thesis_mean',
            '{}', '{}', 't', $2)",
    )
    .bind(trial_id)
    .bind(serde_json::to_string(&input).expect("json"))
    .execute(pool)
    .await
    .expect("result");
}

/// The trials the prediction recompute reads for a horse.
async fn predicted_from(pool: &Pool, horse_id: &HorseId) -> Vec<TrialId> {
    let population = predictions::population(pool).await.expect("population");
    let horse_id = horse_id.to_string();
    let horse = population.iter().find(|h| h.id == horse_id).expect("horse");
    horse
        .trials
        .iter()
        .map(|t| t.trial_id.parse().expect("a trial id"))
        .collect()
}

/// A fresh database with Bella and two uploads of hers, `a` and `b`, stored.
async fn bella_with_trials_a_and_b() -> (Pool, horses::Horse, [TrialId; 2]) {
    let pool = memory().await;
    let h = horses::insert(&pool, &bella()).await.expect("horse");
    let a = stored(&pool, &upload(&h.id, "a", None)).await;
    let b = stored(&pool, &upload(&h.id, "b", None)).await;
    (pool, h, [a, b])
}

#[tokio::test]
async fn an_excluded_trial_is_left_out_of_predictions_until_included_again() {
    let (pool, h, [a, b]) = bella_with_trials_a_and_b().await;
    processed(&pool, &a).await;
    processed(&pool, &b).await;
    assert_eq!(predicted_from(&pool, &h.id).await, [a, b]);
    assert!(
        !find(&pool, &a)
            .await
            .expect("find")
            .expect("there")
            .excluded
    );

    assert_eq!(
        set_excluded(&pool, &a, true).await.expect("exclude"),
        Some(h.id)
    );
    assert_eq!(predicted_from(&pool, &h.id).await, std::slice::from_ref(&b));
    let t = find(&pool, &a).await.expect("find").expect("still there");
    assert!(t.excluded);
    assert_eq!(
        t.status,
        Status::Done,
        "excluding keeps the trial and its result"
    );
    assert_eq!(count(&pool, "trial_results").await, 2);

    set_excluded(&pool, &a, false).await.expect("include");
    assert_eq!(predicted_from(&pool, &h.id).await, [a, b]);
    assert_eq!(
        set_excluded(&pool, &TrialId::fresh(), true)
            .await
            .expect("exclude"),
        None
    );
}

#[tokio::test]
async fn deleting_a_trial_removes_its_rows_and_names_its_horse() {
    let (pool, h, [a, b]) = bella_with_trials_a_and_b().await;
    processed(&pool, &a).await;
    assert_eq!(delete(&pool, &a).await.expect("delete"), Some(h.id));
    assert_eq!(find(&pool, &a).await.expect("find"), None);
    // Its upload, result and job went with it; the other trial's stayed.
    assert_eq!(
        (
            count(&pool, "trials").await,
            count(&pool, "trial_uploads").await
        ),
        (1, 1)
    );
    assert_eq!(
        (
            count(&pool, "trial_results").await,
            count(&pool, "jobs").await
        ),
        (0, 1)
    );
    assert!(find(&pool, &b).await.expect("find").is_some());
    assert!(horses::find(&pool, &h.id).await.expect("find").is_some());
    assert_eq!(delete(&pool, &a).await.expect("again"), None);
}

#[tokio::test]
async fn the_normalised_recorded_at_is_stored_in_its_column() {
    let pool = memory().await;
    let h = horses::insert(&pool, &bella()).await.expect("horse");
    let a = stored(&pool, &upload(&h.id, "a", Some("2026-12-16T08:30:00Z"))).await;
    let b = stored(&pool, &upload(&h.id, "b", None)).await;
    let t = find(&pool, &a).await.expect("find").expect("there");
    assert_eq!(t.recorded_at.as_deref(), Some("2026-12-16T08:30:00Z"));
    assert_eq!(
        find(&pool, &b)
            .await
            .expect("find")
            .expect("there")
            .recorded_at,
        None
    );
    // A field that parses is re-parsed with the rest.
    let w = work(&pool, &a).await.expect("work").expect("there");
    assert_eq!(
        w.metadata_fields.get("recorded_at").map(String::as_str),
        Some("2026-12-16T08:30:00Z")
    );
}

#[tokio::test]
async fn trials_stored_before_the_migration_keep_their_text_and_still_reprocess() {
    // Trials of every kind of stored date, each its own id.
    const DATE: &str = "0190b5c2-7e1d-7c3a-9f55-0000000000d1";
    const FREE: &str = "0190b5c2-7e1d-7c3a-9f55-0000000000d2";
    const NONE: &str = "0190b5c2-7e1d-7c3a-9f55-0000000000d3";
    const FEB31: &str = "0190b5c2-7e1d-7c3a-9f55-0000000000d4";
    let pool = before_centre_records().await;
    sqlx::query("INSERT INTO horses VALUES ('0190b5c2-7e1d-7c3a-9f55-0000000000a1', 'Bella', 'QH', 'qh', 510, NULL, NULL, NULL, NULL, 0, 't', 't')")
        .execute(&pool)
        .await
        .expect("horse");
    for (id, text) in [
        (DATE, Some("2026-12-16")),
        (FREE, Some("morning session")),
        (NONE, None),
        (FEB31, Some("2026-02-31")),
    ] {
        let fields = match text {
            Some(t) => serde_json::json!({"side": "left", "Recorded_At": t}),
            None => serde_json::json!({"side": "left"}),
        };
        let metadata = serde_json::json!({"side": "left", "recorded_at": text});
        sqlx::query(
            "INSERT INTO trials (id, horse_id, status, content_type, format, sha256, size_bytes, metadata_fields, metadata,
                options, side, sample_rate_hz, row_count, warnings, created_at, updated_at)
             VALUES ($1, '0190b5c2-7e1d-7c3a-9f55-0000000000a1', 'done', 'text/csv', 'csv', $1, 1, $2, $3, '{}', 'left', 200, 10, '[]', 't', 't')",
        )
        .bind(id)
        .bind(fields.to_string())
        .bind(metadata.to_string())
        .execute(&pool)
        .await
        .expect("trial");
        sqlx::query("INSERT INTO trial_uploads VALUES ($1, x'00')")
            .bind(id)
            .execute(&pool)
            .await
            .expect("upload");
    }
    crate::db::migrate(&pool)
        .await
        .expect("the centre-record migration");
    let trial = |id: &'static str| {
        let pool = pool.clone();
        async move {
            find(&pool, &id.parse().unwrap())
                .await
                .expect("find")
                .expect("kept")
        }
    };
    // A real YYYY-MM-DD date becomes the column; anything else stays text only.
    assert_eq!(trial(DATE).await.recorded_at.as_deref(), Some("2026-12-16"));
    assert_eq!(trial(FEB31).await.recorded_at, None);
    assert_eq!(trial(NONE).await.recorded_at, None);
    let free = trial(FREE).await;
    assert_eq!(free.recorded_at, None);
    assert!(!free.excluded);
    assert_eq!(
        free.metadata["recorded_at"], "morning session",
        "the old text stays readable"
    );
    assert_eq!(
        free.metadata_fields.get("Recorded_At").map(String::as_str),
        Some("morning session")
    );
    // Reprocessing re-parses the fields: the free text, which the parser now refuses,
    // is left out; the date is kept.
    let w = work(&pool, &FREE.parse().unwrap())
        .await
        .expect("work")
        .expect("there");
    assert_eq!(w.metadata_fields.keys().collect::<Vec<_>>(), ["side"]);
    let w = work(&pool, &DATE.parse().unwrap())
        .await
        .expect("work")
        .expect("there");
    assert_eq!(
        w.metadata_fields.get("Recorded_At").map(String::as_str),
        Some("2026-12-16")
    );
}

#[tokio::test]
async fn format_and_side_are_read_back_typed_and_an_unknown_side_is_an_error_naming_it() {
    let (pool, h, [lab, _]) = bella_with_trials_a_and_b().await;
    let phone = stored(
        &pool,
        &NewTrial {
            format: Format::Imu,
            side: None,
            ..upload(&h.id, "phone", None)
        },
    )
    .await;
    let read = |id| {
        let pool = pool.clone();
        async move { find(&pool, &id).await.expect("find").expect("there") }
    };
    let (lab_trial, phone_trial) = (read(lab).await, read(phone).await);
    assert_eq!(
        (lab_trial.format, lab_trial.side),
        (Format::Csv, Some(Side::Left))
    );
    assert_eq!((phone_trial.format, phone_trial.side), (Format::Imu, None));
    let stored_side: String = sqlx::query_scalar("SELECT side FROM trials WHERE id = $1")
        .bind(phone)
        .fetch_one(&pool)
        .await
        .expect("side");
    assert_eq!(stored_side, crate::db::NO_SIDE);

    sqlx::query("UPDATE trials SET side = 'middle' WHERE id = $1")
        .bind(lab)
        .execute(&pool)
        .await
        .expect("update");
    let e = find(&pool, &lab).await.expect_err("an unknown side");
    assert!(e.to_string().contains("`middle` is not a side"), "{e}");
}

/// The format names are the schema's: the `trials` CHECK lists them.
#[test]
fn the_format_names_are_the_ones_the_schema_checks() {
    let schema = include_str!("../../../migrations/sqlite/20261216170001_phone_recordings.sql");
    for f in Format::ALL {
        assert!(schema.contains(&format!("'{f}'")), "{f} is in the CHECK");
    }
}
