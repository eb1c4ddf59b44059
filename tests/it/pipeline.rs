//! The whole pipeline on synthetic trials whose truth is known: joint forces from analytic
//! kinematics, stride detection, fitting, and the rejections a user meets.

use std::collections::BTreeMap;

use horseback::ingest::{parse_csv, IngestOptions, Side};
use horseback::model::gait::StrideTimeSource;
use horseback::pipeline::{process, ModelKind, ProcessError, ProcessOptions, TrialResult};
use horseback::synth::{generate, Platforms, SynthParams, SynthTrial};

fn noise_free(seed: u64, breed: &str, mass_kg: f64) -> SynthParams {
    let mut p = SynthParams::new(seed, breed, mass_kg);
    p.noise_n = 0.0;
    p.marker_noise_mm = 0.0;
    p.grf_noise_n = 0.0;
    p
}

fn meta(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn run_csv(
    csv: &str,
    metadata: &[(&str, &str)],
    mass_kg: f64,
) -> Result<TrialResult, ProcessError> {
    let trial = parse_csv(csv.as_bytes(), &meta(metadata), &IngestOptions::default())
        .expect("the synthetic CSV parses");
    process(&trial, &ProcessOptions::new(mass_kg))
}

fn run(t: &SynthTrial, metadata: &[(&str, &str)]) -> TrialResult {
    run_csv(&t.to_csv(), metadata, t.params.mass_kg).expect("the synthetic trial processes")
}

/// RMS difference over the stride relative to the truth's peak, comparing the result's
/// sample `i` with the truth's sample `i + shift`, where `shift` is how many samples after
/// the true strike the pipeline detected it (the threshold crossing).
fn rms_rel_to_peak(result: &[f64], truth: &[f64], shift: usize) -> f64 {
    let n = truth.len();
    assert_eq!(result.len(), n);
    let sse: f64 = (0..n)
        .map(|i| (result[i] - truth[(i + shift) % n]).powi(2))
        .sum();
    (sse / n as f64).sqrt() / truth.iter().copied().fold(f64::MIN, f64::max)
}

fn strike_shift(r: &TrialResult, t: &SynthTrial) -> usize {
    let shift = ((r.stride.fore_strike_s - t.truth.fore_strike_s) * r.sample_rate_hz).round();
    assert!(
        (0.0..=2.0).contains(&shift),
        "strike detected {shift} samples from the truth"
    );
    shift as usize
}

#[test]
fn joint_forces_from_the_full_pipeline_match_the_analytic_truth_within_one_percent_of_peak() {
    // Filtering included. The synthetic hoof goes from rest to a stride length in ~35-40%
    // of the stride, with content above 6 Hz around lift-off, so these trials are filtered
    // at 12 Hz; at the 6 Hz default those accelerations are attenuated (README, "Model
    // assumptions").
    for (seed, breed, mass, platforms) in [
        (1, "Thoroughbred", 576.0, Platforms::Single),
        (2, "Quarter Horse", 454.0, Platforms::Two),
        (3, "Paso Fino", 368.0, Platforms::Single),
        (4, "Haflinger", 480.0, Platforms::Two),
    ] {
        let mut p = noise_free(seed, breed, mass);
        p.platforms = platforms;
        let t = generate(&p).unwrap();
        let r = run(&t, &[("filter_cutoff_hz", "12")]);
        let shift = strike_shift(&r, &t);
        let fore = rms_rel_to_peak(
            r.series.fore_top_force_n.as_ref().unwrap(),
            &t.truth.fore_top_force_n,
            shift,
        );
        let hip = rms_rel_to_peak(
            r.series.hip_force_n.as_ref().unwrap(),
            &t.truth.hip_force_n,
            shift,
        );
        eprintln!(
            "seed {seed} {breed}: fore top force RMS {:.3}% of peak, hip {:.3}%",
            fore * 100.0,
            hip * 100.0
        );
        assert!(
            fore < 0.01,
            "seed {seed}: fore top force RMS error {:.3}% of peak",
            fore * 100.0
        );
        assert!(
            hip < 0.01,
            "seed {seed}: hip force RMS error {:.3}% of peak",
            hip * 100.0
        );
    }
}

#[test]
fn without_filtering_noise_free_markers_give_the_exact_inverse_dynamics() {
    // Central differences of exact positions at 200 Hz: only O(h²) differentiation error.
    let t = generate(&noise_free(5, "Thoroughbred", 535.0)).unwrap();
    let r = run(&t, &[("filter_cutoff_hz", "0")]);
    let shift = strike_shift(&r, &t);
    let fore = rms_rel_to_peak(
        r.series.fore_top_force_n.as_ref().unwrap(),
        &t.truth.fore_top_force_n,
        shift,
    );
    let hip = rms_rel_to_peak(
        r.series.hip_force_n.as_ref().unwrap(),
        &t.truth.hip_force_n,
        shift,
    );
    assert!(fore < 0.002 && hip < 0.002, "fore {fore}, hip {hip}");
}

#[test]
fn stride_time_and_hind_phase_come_from_the_hoof_markers() {
    let t = generate(&noise_free(6, "Quarter Horse", 500.0)).unwrap();
    let r = run(&t, &[]);
    assert_eq!(r.stride.source, StrideTimeSource::Kinematics);
    assert!(!r.stride.estimated);
    let one_sample = 1.0 / r.sample_rate_hz;
    assert!(
        (r.stride.time_s - t.truth.stride_time_s).abs() <= 2.0 * one_sample,
        "{} vs {}",
        r.stride.time_s,
        t.truth.stride_time_s
    );
    assert!(
        (r.stride.hind_phase - t.truth.hind_phase).abs() <= 2.0 / t.truth.samples_per_stride as f64
    );
    // Stance ≈ duty factor × stride.
    assert!(
        (r.stride.fore_stance_s - t.truth.duty_factor * t.truth.stride_time_s).abs()
            < 3.0 * one_sample
    );
}

#[test]
fn the_stride_time_in_the_metadata_overrides_detection() {
    let t = generate(&noise_free(7, "Thoroughbred", 540.0)).unwrap();
    let r = run(&t, &[("stride_time_s", "1.2")]);
    assert_eq!(r.stride.source, StrideTimeSource::Metadata);
    assert_eq!(r.stride.samples, 240);
}

#[test]
fn a_noise_free_fit_reproduces_the_back_force() {
    let t = generate(&noise_free(8, "Thoroughbred", 535.0)).unwrap();
    let r = run(&t, &[("filter_cutoff_hz", "12")]);
    let fit = r.fit.as_ref().expect("the trial has back sensors");
    assert!(fit.r > 0.999, "r = {}", fit.r);
    let measured = r.series.back_force_measured_n.as_ref().unwrap();
    // The measured series is the model's back force for the true coefficients.
    let shift = strike_shift(&r, &t);
    let n = measured.len();
    for (i, m) in measured.iter().enumerate() {
        assert!(
            (m - t.truth.back_force_n[(i + shift) % n]).abs()
                < 1e-3 * t.truth.back_force_n[(i + shift) % n].abs() + 1e-3
        );
    }
    assert_eq!(r.load_kg, 12.0);
    assert!(r.metrics.dynamic_load_factor.unwrap() > 0.0);
}

#[test]
fn a_trial_without_markers_runs_the_approximate_model_and_says_so() {
    let t = generate(&noise_free(9, "Paso Fino", 368.0)).unwrap();
    let csv = drop_columns(&t.to_csv(), |name| {
        name.ends_with("_mm") && name != "cop_y_mm"
    });
    let r = run_csv(&csv, &[], 368.0).unwrap();
    assert_eq!(r.model, ModelKind::Approximate);
    assert!(
        r.warnings.iter().any(|w| w.contains("approximate model")),
        "{:?}",
        r.warnings
    );
    assert!(r.series.fore_top_force_n.is_none());
    assert_eq!(r.stride.source, StrideTimeSource::DutyFactor);
    assert!(r.stride.estimated);
    // The back model's inputs are the vertical GRFs; their peaks are the truth's.
    assert!(
        (r.peaks.fore_grf_z_n - t.truth.fore_peak_grf_z_n).abs() < 0.01 * t.truth.fore_peak_grf_z_n
    );
}

#[test]
fn a_partial_marker_set_names_the_missing_markers() {
    let t = generate(&noise_free(10, "Thoroughbred", 500.0)).unwrap();
    let csv = drop_columns(&t.to_csv(), |name| name.starts_with("fore_elbow_"));
    let err = run_csv(&csv, &[], 500.0).unwrap_err();
    assert!(err.to_string().contains("`fore_elbow`"), "{err}");
}

#[test]
fn a_trial_that_ends_before_the_hind_stride_is_complete_is_rejected_with_the_times() {
    let t = generate(&noise_free(11, "Thoroughbred", 500.0)).unwrap();
    // Keep the rows up to 0.1 s after the hind stance: the stance is whole, the stride not.
    let cut_s = t.truth.hind_strike_s + t.truth.duty_factor * t.truth.stride_time_s + 0.1;
    let csv: String = keep_rows(&t.to_csv(), |time| time <= cut_s);
    let err = run_csv(&csv, &[], 500.0).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("does not cover a full hind stride"), "{msg}");
    // It names when the markers are needed until, and when the trial ends.
    let needed = t.truth.hind_strike_s + t.truth.stride_time_s;
    let one_sample = 1.0 / t.params.sample_rate_hz;
    assert!(
        [needed, needed + one_sample]
            .iter()
            .any(|v| msg.contains(&format!("needed until t = {v:.3} s"))),
        "{msg}"
    );
    let last = (cut_s * t.params.sample_rate_hz).floor() / t.params.sample_rate_hz;
    assert!(msg.contains(&format!("ends at t = {last:.3} s")), "{msg}");
}

#[test]
fn a_platform_loaded_for_longer_than_a_stance_is_rejected_as_two_hooves() {
    let t = generate(&noise_free(12, "Thoroughbred", 500.0)).unwrap();
    // Fill the gap between the fore and hind stances with load: one long loading.
    let csv = map_column(&t.to_csv(), "grf_z_n", |time, v| {
        if time > t.truth.fore_strike_s && time < t.truth.hind_strike_s + 0.1 {
            v.max(800.0)
        } else {
            v
        }
    });
    let err = run_csv(&csv, &[], 500.0).unwrap_err();
    assert!(
        err.to_string().contains("both hooves loaded the platform"),
        "{err}"
    );
}

#[test]
fn a_trot_is_stored_but_refused_for_modelling() {
    let t = generate(&noise_free(13, "Thoroughbred", 500.0)).unwrap();
    let err = run_csv(&t.to_csv(), &[("gait", "trot")], 500.0).unwrap_err();
    assert!(matches!(err, ProcessError::Refused(_)));
    assert!(err.to_string().contains("only the walk"), "{err}");
}

#[test]
fn a_right_side_trial_is_reported_as_such() {
    let mut p = noise_free(14, "Quarter Horse", 520.0);
    p.side = Side::Right;
    let t = generate(&p).unwrap();
    let r = run(&t, &[("side", "right")]);
    assert_eq!(r.side, Side::Right);
}

#[test]
fn the_lame_side_carries_less_vertical_force() {
    let sound = generate(&noise_free(15, "Thoroughbred", 431.0)).unwrap();
    let mut p = noise_free(15, "Thoroughbred", 431.0);
    p.grf_scale = 0.9;
    let lame = generate(&p).unwrap();
    let (a, b) = (run(&sound, &[]), run(&lame, &[]));
    let ratio = b.peaks.fore_grf_z_n / a.peaks.fore_grf_z_n;
    assert!((ratio - 0.9).abs() < 0.01, "{ratio}");
}

// --- CSV surgery for the tests -------------------------------------------------------

fn split_csv(csv: &str) -> (Vec<&str>, Vec<&str>, Vec<&str>) {
    let mut comments = Vec::new();
    let mut lines = csv.lines().filter(|l| {
        if l.starts_with('#') {
            comments.push(*l);
            false
        } else {
            true
        }
    });
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<&str> = lines.collect();
    (comments, header, rows)
}

fn drop_columns(csv: &str, drop: impl Fn(&str) -> bool) -> String {
    let (comments, header, rows) = split_csv(csv);
    let keep: Vec<usize> = (0..header.len()).filter(|&i| !drop(header[i])).collect();
    let mut out: Vec<String> = comments.iter().map(|s| s.to_string()).collect();
    out.push(
        keep.iter()
            .map(|&i| header[i])
            .collect::<Vec<_>>()
            .join(","),
    );
    for r in rows {
        let f: Vec<&str> = r.split(',').collect();
        out.push(keep.iter().map(|&i| f[i]).collect::<Vec<_>>().join(","));
    }
    out.join("\n") + "\n"
}

fn keep_rows(csv: &str, keep: impl Fn(f64) -> bool) -> String {
    let (comments, header, rows) = split_csv(csv);
    let mut out: Vec<String> = comments.iter().map(|s| s.to_string()).collect();
    out.push(header.join(","));
    out.extend(
        rows.iter()
            .filter(|r| keep(r.split(',').next().unwrap().parse().unwrap()))
            .map(|s| s.to_string()),
    );
    out.join("\n") + "\n"
}

fn map_column(csv: &str, column: &str, f: impl Fn(f64, f64) -> f64) -> String {
    let (comments, header, rows) = split_csv(csv);
    let j = header.iter().position(|h| *h == column).unwrap();
    let mut out: Vec<String> = comments.iter().map(|s| s.to_string()).collect();
    out.push(header.join(","));
    for r in rows {
        let mut fields: Vec<String> = r.split(',').map(str::to_string).collect();
        let time: f64 = fields[0].parse().unwrap();
        let v: f64 = fields[j].parse().unwrap();
        fields[j] = format!("{:.4}", f(time, v));
        out.push(fields.join(","));
    }
    out.join("\n") + "\n"
}

#[test]
fn with_sensor_noise_the_thesis_acceptance_compares_smoothed_shapes_and_holds() {
    // 2 N white noise on the back force: on raw samples, noise makes dozens of 5%-prominence
    // peaks; the acceptance compares both series smoothed alike (fit::MEASURED_SMOOTHING_HZ).
    let mut accepted = 0;
    for seed in 20..25 {
        let mut p = SynthParams::new(seed, "Quarter Horse", 500.0);
        p.noise_n = 2.0;
        let t = generate(&p).unwrap();
        let r = run(&t, &[]);
        let fit = r.fit.unwrap();
        assert!(fit.r > 0.95, "seed {seed}: r = {}", fit.r);
        assert!(
            fit.rmse_n < 3.0,
            "seed {seed}: RMSE {} N with 2 N noise",
            fit.rmse_n
        );
        if fit.thesis_acceptance {
            accepted += 1;
        }
    }
    assert!(
        accepted >= 4,
        "acceptance held in {accepted} of 5 noisy trials"
    );
}

#[test]
fn both_hoof_markers_standing_on_the_platform_during_a_loading_are_rejected() {
    // The hind hoof marker put where the fore hoof is, at the same times: both hooves on
    // the ground within the platform's size while the platform is loaded.
    let t = generate(&noise_free(16, "Quarter Horse", 500.0)).unwrap();
    let csv = t.to_csv();
    let (comments, header, rows) = split_csv(&csv);
    let src_y = header
        .iter()
        .position(|h| *h == "fore_coffin_y_mm")
        .unwrap();
    let src_z = header
        .iter()
        .position(|h| *h == "fore_coffin_z_mm")
        .unwrap();
    let dst_y = header
        .iter()
        .position(|h| *h == "hind_coffin_y_mm")
        .unwrap();
    let dst_z = header
        .iter()
        .position(|h| *h == "hind_coffin_z_mm")
        .unwrap();
    let mut out: Vec<String> = comments.iter().map(|s| s.to_string()).collect();
    out.push(header.join(","));
    for r in rows {
        let mut f: Vec<&str> = r.split(',').collect();
        f[dst_y] = f[src_y];
        f[dst_z] = f[src_z];
        out.push(f.join(","));
    }
    let err = run_csv(&(out.join("\n") + "\n"), &[], 500.0).unwrap_err();
    assert!(
        err.to_string()
            .contains("hoof markers were both on the ground"),
        "{err}"
    );
}
