//! ISB inverse-dynamics benchmark (van den Bogert & de Koning 1996), validation README §2:
//! a noise-free forward-dynamics simulation of running at 10 kHz whose true joint moments
//! and joint-force magnitudes are known. The data have no licence stated, so they are read
//! from `../shared/validation/isb_invdyn/` and the test skips when that is absent.
//!
//! Mapping to our frame: the ISB's x forward / y up is our (y, z). `all.mom` holds the
//! moment the proximal segment exerts on the distal segment, counter-clockwise positive with
//! x forward and y up; our `M_p,i` is the moment on segment `i` from the segment above,
//! counter-clockwise positive with y forward and z up: the same quantity, same sign, so
//! `all.mom[hip, knee, ankle] = M_p[thigh, shank, foot]` with no sign change.
//! `all.fmg` holds joint-force magnitudes: `|P_i|`.

use horseback::model::invdyn::solve_chain;
use horseback::model::kinematics::segment_motion;
use horseback::model::Vec2;
use std::path::Path;

fn read_columns(path: &Path, ncols: usize) -> Vec<Vec<f64>> {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let mut cols = vec![Vec::new(); ncols];
    for (i, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let vals: Vec<f64> = line
            .split_whitespace()
            .map(|v| {
                v.parse()
                    .unwrap_or_else(|e| panic!("{} line {}: {e}", path.display(), i + 1))
            })
            .collect();
        assert_eq!(vals.len(), ncols, "{} line {}", path.display(), i + 1);
        for (c, v) in cols.iter_mut().zip(vals) {
            c.push(v);
        }
    }
    cols
}

fn points(y: &[f64], z: &[f64]) -> Vec<Vec2> {
    y.iter().zip(z).map(|(&y, &z)| Vec2::new(y, z)).collect()
}

fn percentile(mut v: Vec<f64>, p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let idx = ((p / 100.0) * (v.len() - 1) as f64).round() as usize;
    v[idx]
}

#[test]
fn isb_benchmark_moments_and_force_magnitudes_from_positions_alone() {
    let Some(dir) = crate::support::validation_dir("isb_benchmark") else {
        return;
    };
    let dir = dir.join("isb_invdyn");
    let fs = 10_000.0;
    let kin = read_columns(&dir.join("all.kin"), 8);
    let frc = read_columns(&dir.join("all.frc"), 3);
    let mom = read_columns(&dir.join("all.mom"), 3);
    let fmg = read_columns(&dir.join("all.fmg"), 3);
    let n = kin[0].len();
    assert_eq!(n, 6001);

    let hip = points(&kin[0], &kin[1]);
    let knee = points(&kin[2], &kin[3]);
    let ankle = points(&kin[4], &kin[5]);
    let toe = points(&kin[6], &kin[7]);
    let along = |p: &[Vec2], d: &[Vec2], f: f64| -> Vec<Vec2> {
        p.iter().zip(d).map(|(p, d)| p + (d - p) * f).collect()
    };

    // Inertial properties from the ISB page (README §2); CoM fraction from the proximal joint.
    let foot = segment_motion("foot", 1.00, 0.0200, &toe, &ankle, &ankle, fs);
    let shank_com = along(&knee, &ankle, 0.4334975);
    let shank = segment_motion("shank", 2.86, 0.042996389, &ankle, &knee, &shank_com, fs);
    let thigh_com = along(&hip, &knee, 0.4323725);
    let thigh = segment_motion("thigh", 6.85, 0.145361267, &knee, &hip, &thigh_com, fs);

    let grf = points(&frc[0], &frc[1]);
    let cop: Vec<Vec2> = frc[2].iter().map(|&x| Vec2::new(x, 0.0)).collect();
    let out = solve_chain(&[foot, shank, thigh], &grf, &cop);

    // Stance, 1-based samples 3001..=5195, minus ±5 samples around the contact-state changes
    // the README names (central differences straddle a kink there).
    let excluded = [3001usize, 3146, 3147, 3148, 3149, 3196, 3416];
    let compared: Vec<usize> = (3001..=5195)
        .filter(|s: &usize| excluded.iter().all(|e: &usize| s.abs_diff(*e) > 5))
        .map(|s| s - 1)
        .collect();
    assert!(compared.len() > 2100);

    // Reference columns: hip, knee, ankle; our chain: foot, shank, thigh.
    let names = ["hip", "knee", "ankle"];
    let ours = [2usize, 1, 0];
    let moment_tol_nm = 0.1;
    // README: `all.fmg` reproduced "to about 1 N" by its independent re-derivation. We hold
    // the 99th percentile to 1.0 N (peak joint forces are a few kN, so 0.05% or better).
    let force_tol_n = 1.0;
    for (j, name) in names.iter().enumerate() {
        let loads = &out[ours[j]];
        let dm: Vec<f64> = compared
            .iter()
            .map(|&k| (loads.moment_nm[k] - mom[j][k]).abs())
            .collect();
        let df: Vec<f64> = compared
            .iter()
            .map(|&k| (loads.force[k].norm() - fmg[j][k]).abs())
            .collect();
        let (m50, m99, mmax) = (
            percentile(dm.clone(), 50.0),
            percentile(dm.clone(), 99.0),
            percentile(dm, 100.0),
        );
        let (f50, f99, fmax) = (
            percentile(df.clone(), 50.0),
            percentile(df.clone(), 99.0),
            percentile(df, 100.0),
        );
        eprintln!(
            "ISB {name}: |moment error| N·m p50 {m50:.4} p99 {m99:.4} max {mmax:.3}; |force error| N p50 {f50:.4} p99 {f99:.4} max {fmax:.3} ({} samples)",
            compared.len()
        );
        assert!(
            m99 < moment_tol_nm,
            "{name} moment 99th percentile {m99} N·m ≥ {moment_tol_nm}"
        );
        assert!(
            f99 < force_tol_n,
            "{name} force 99th percentile {f99} N ≥ {force_tol_n}"
        );
    }

    // The moments are exactly 0 in swing in the reference, and our GRF is 0 there too; the
    // sign of the ankle moment in mid-stance is plantarflexor (negative), as the README says.
    let mid = 4000;
    assert!(out[0].moment_nm[mid] < -50.0 && mom[2][mid] < -50.0);
}
