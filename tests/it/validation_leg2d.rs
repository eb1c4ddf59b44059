//! van den Bogert's `leg2d.m` on real treadmill gait (csu-hmc/GaitAnalysisToolKit,
//! Apache-2.0), validation README §3: the ankle moment and ankle force from raw markers and
//! force-plate data, against the reference output `refresults`.
//!
//! The inputs and the reference are copied in `tests/fixtures/leg2d_csu/` (see its
//! README.md for source, commit and licence), so this test runs in a fresh clone.
//!
//! What we do, following the README's description of leg2d (its code was not copied):
//! - markers gap-filled by linear interpolation (the NaN dropouts; leg2d instead filters the
//!   valid samples and interpolates the filtered signal, which differs only near the gaps),
//!   then our zero-lag Butterworth (2nd order forward and backward) at 4/0.802 Hz single-pass
//!   cutoff: the reference was made with cutoff 4 Hz and Winter's dual-pass correction;
//! - central second differences at 100 Hz;
//! - foot: the HEE→MT5 line gives the angle, CoM at its middle (Winter fraction 0.5), mass
//!   0.0145·M, `I = m (0.475 L)²` with `L` the mean HEE–MT5 distance; the ankle joint is at
//!   the LM marker; body mass M = 67.2 kg;
//! - the force-plate load (Fx, Fy, Mz about the global origin), low-pass filtered like the
//!   markers (leg2d does), is the foot's distal load, applied at (0, 0) with Mz as the free
//!   moment.
//!
//! Only the ankle columns are compared: the reference predates a fix in leg2d (April 2014)
//! before which every segment used the foot's mass fraction and radius of gyration, so its
//! hip and knee kinetics are not physically correct; the ankle does not depend on that.
//!
//! Conventions: leg2d's X forward / Y up is our (y, z). Its ankle moment is positive for
//! plantarflexion; our `M_p` (moment on the foot from the shank, counter-clockwise with the
//! toes forward) is negative for plantarflexion, so `reference = −M_p / M`. Its joint force
//! is the force on the distal segment's proximal end in global axes: our `P` / M.

use horseback::model::filter::{dual_pass_corrected_cutoff_hz, low_pass_zero_lag};
use horseback::model::invdyn::solve_chain_with_moment;
use horseback::model::kinematics::segment_motion;
use horseback::model::Vec2;
use std::path::PathBuf;

const BODY_MASS_KG: f64 = 67.2;
const FS_HZ: f64 = 100.0;

fn fixture_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/leg2d_csu")
}

/// Rows of whitespace-separated numbers (`NaN` allowed); lines starting with `%` skipped.
fn read_raw(path: &std::path::Path) -> Vec<Vec<f64>> {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.starts_with('%') && !l.trim().is_empty())
        .map(|l| {
            l.split_whitespace()
                .map(|v| v.parse().unwrap_or_else(|e| panic!("{v:?}: {e}")))
                .collect()
        })
        .collect()
}

/// The reference CSV: a header, then rows of numbers.
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("CSV has a header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or_else(|e| panic!("{v:?}: {e}")))
                .collect()
        })
        .collect();
    (header, rows)
}

/// Linear interpolation over NaN gaps (the ends held at the nearest valid value).
fn fill_gaps(x: &[f64]) -> Vec<f64> {
    let valid: Vec<usize> = (0..x.len()).filter(|&i| x[i].is_finite()).collect();
    assert!(!valid.is_empty());
    (0..x.len())
        .map(|i| {
            if x[i].is_finite() {
                return x[i];
            }
            let after = valid.iter().position(|&v| v > i);
            match after {
                None => x[*valid.last().expect("non-empty")],
                Some(0) => x[valid[0]],
                Some(j) => {
                    let (a, b) = (valid[j - 1], valid[j]);
                    x[a] + (x[b] - x[a]) * (i - a) as f64 / (b - a) as f64
                }
            }
        })
        .collect()
}

fn column(rows: &[Vec<f64>], c: usize) -> Vec<f64> {
    rows.iter().map(|r| r[c]).collect()
}

#[test]
fn leg2d_ankle_moment_and_force_match_the_reference_in_the_interior() {
    let dir = fixture_dir();
    let raw = read_raw(&dir.join("rawdata.txt"));
    let (header, reference) = read_csv(&dir.join("refresults.derived.csv"));
    assert_eq!(raw.len(), 301);
    assert_eq!(reference.len(), 301);
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("column {name}"))
    };
    let (c_m, c_fx, c_fy) = (
        col("ankle_moment_Nm_per_kg"),
        col("ankle_Fx_N_per_kg"),
        col("ankle_Fy_N_per_kg"),
    );

    let cutoff = dual_pass_corrected_cutoff_hz(4.0);
    let marker = |c: usize| -> Vec<Vec2> {
        let f = |c: usize| {
            low_pass_zero_lag(&fill_gaps(&column(&raw, c)), FS_HZ, cutoff)
                .expect("cutoff below Nyquist")
        };
        f(c).into_iter()
            .zip(f(c + 1))
            .map(|(y, z)| Vec2::new(y, z))
            .collect()
    };
    // rawdata columns: time, SHO, GTRO, LEK, LM, HEE, MT5 (x, y each), Fx, Fy, Mz.
    let ankle = marker(7);
    let heel = marker(9);
    let mt5 = marker(11);
    // leg2d filters the force-plate signals with the same filter as the markers (as van
    // den Bogert & de Koning 1996 recommend); without that the ankle moment differs by up
    // to 0.13 N·m/kg at heel strike.
    let filtered = |c: usize| {
        low_pass_zero_lag(&column(&raw, c), FS_HZ, cutoff).expect("cutoff below Nyquist")
    };
    let grf: Vec<Vec2> = filtered(13)
        .into_iter()
        .zip(filtered(14))
        .map(|(y, z)| Vec2::new(y, z))
        .collect();
    let free_moment = filtered(15);

    let foot_len = heel
        .iter()
        .zip(&mt5)
        .map(|(h, t)| (t - h).norm())
        .sum::<f64>()
        / heel.len() as f64;
    let mass = 0.0145 * BODY_MASS_KG;
    let inertia = mass * (0.475 * foot_len).powi(2);
    let com: Vec<Vec2> = heel.iter().zip(&mt5).map(|(h, t)| (h + t) / 2.0).collect();
    // The foot's angle comes from the HEE→MT5 line (distal = MT5, proximal = HEE for
    // `segment_motion`'s angle); the proximal joint, where the loads are reported, is LM.
    let mut foot = segment_motion("foot", mass, inertia, &mt5, &heel, &com, FS_HZ);
    foot.proximal = ankle;
    let origin = vec![Vec2::zeros(); raw.len()];
    let out = solve_chain_with_moment(&[foot], &grf, &origin, Some(&free_moment));
    let ankle_loads = &out[0];

    // Interior: the README quotes 0.003 N·m/kg in the interior and 0.06 near the ends, where
    // leg2d's filter (not re-initialised between passes) differs from a plain filtfilt.
    // We leave out 20 samples (0.2 s, one filter cutoff period) at each end.
    let interior = 20..raw.len() - 20;
    let mut worst_m: (f64, usize) = (0.0, 0);
    let mut worst_f: (f64, usize) = (0.0, 0);
    for k in interior.clone() {
        let m = -ankle_loads.moment_nm[k] / BODY_MASS_KG;
        let dm = (m - reference[k][c_m]).abs();
        let f = ankle_loads.force[k] / BODY_MASS_KG;
        let df = (f.x - reference[k][c_fx])
            .abs()
            .max((f.y - reference[k][c_fy]).abs());
        if dm > worst_m.0 {
            worst_m = (dm, k);
        }
        if df > worst_f.0 {
            worst_f = (df, k);
        }
    }
    let peak = interior
        .clone()
        .map(|k| reference[k][c_m])
        .fold(f64::MIN, f64::max);
    eprintln!(
        "leg2d ankle (interior samples {}..{}): max |moment error| {:.6} N·m/kg at sample {} (peak {peak:.3}); max |force component error| {:.6} N/kg at sample {}",
        interior.start, interior.end, worst_m.0, worst_m.1, worst_f.0, worst_f.1
    );
    assert!(
        (peak - 1.79).abs() < 0.01,
        "reference peak ankle moment {peak} (README: 1.79 N·m/kg)"
    );
    assert!(
        worst_m.0 < 0.003,
        "ankle moment off by {} N·m/kg at sample {}",
        worst_m.0,
        worst_m.1
    );
    // README gives no force figure; 0.03 N/kg is about 2 N, 0.3% of the 10.2 N/kg peak.
    assert!(
        worst_f.0 < 0.03,
        "ankle force off by {} N/kg at sample {}",
        worst_f.0,
        worst_f.1
    );
}
