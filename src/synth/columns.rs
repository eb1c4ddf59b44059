//! The synthetic trial's measured columns: the force plates' (one under both hooves, or
//! one for each), the markers' and the back sensors', each with its noise.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{Limb, Platforms, SynthParams, Times, COP_AHEAD_M, PLATFORM_Y_M, SENSOR_SHARE};
use crate::model::Vec2;

/// Where each hoof lands on the runway, m: both on the platform, the hind tracking up into
/// the fore's print.
const ORIGINS_M: [f64; 2] = [PLATFORM_Y_M, PLATFORM_Y_M + 0.02];

/// The centre of pressure, mm along the runway, of `limb` at `tc` into its cycle (0 off the
/// platform).
fn cop_mm(limb: &Limb, tc: f64, origin: f64) -> f64 {
    if limb.platform_grf(tc).y > 0.0 {
        (origin + limb.hoof(tc).x + COP_AHEAD_M) * 1000.0
    } else {
        0.0
    }
}

/// The platforms' columns: only the platform stance of each hoof is measured, with noise
/// on each force component; one platform under both hooves, or one for each.
pub(super) fn grf_columns(
    params: &SynthParams,
    times: &Times,
    limbs: [&Limb; 2],
    rng: &mut ChaCha8Rng,
) -> Vec<(String, Vec<f64>)> {
    let strikes = [times.fore_strike_s, times.hind_strike_s];
    let grfs: Vec<Vec<Vec2>> = (0..2)
        .map(|h| {
            times
                .time
                .iter()
                .map(|&t| limbs[h].platform_grf(t - strikes[h]))
                .collect()
        })
        .collect();
    let grf_noise = Normal::new(0.0, params.grf_noise_n.max(1e-300)).expect("finite positive sd");
    let mut noisy = |v: f64| {
        if params.grf_noise_n > 0.0 {
            v + grf_noise.sample(rng)
        } else {
            v
        }
    };
    let mut columns = Vec::new();
    match params.platforms {
        Platforms::Single => {
            let (mut gy, mut gz, mut cy) = (Vec::new(), Vec::new(), Vec::new());
            for (i, &t) in times.time.iter().enumerate() {
                let f = grfs[0][i] + grfs[1][i];
                let loaded = f.y > 0.0;
                gy.push(if loaded { noisy(f.x) } else { 0.0 });
                gz.push(if loaded { noisy(f.y) } else { 0.0 });
                cy.push(match (0..2).find(|&h| grfs[h][i].y > 0.0) {
                    Some(h) => cop_mm(limbs[h], t - strikes[h], ORIGINS_M[h]),
                    None => 0.0,
                });
            }
            columns.push(("grf_y_n".into(), gy));
            columns.push(("grf_z_n".into(), gz));
            columns.push(("cop_y_mm".into(), cy));
        }
        Platforms::Two => {
            for (h, name) in ["fore", "hind"].into_iter().enumerate() {
                let grf = &grfs[h];
                let y = grf
                    .iter()
                    .map(|f| if f.y > 0.0 { noisy(f.x) } else { 0.0 })
                    .collect();
                let z = grf
                    .iter()
                    .map(|f| if f.y > 0.0 { noisy(f.y) } else { 0.0 })
                    .collect();
                let c = times
                    .time
                    .iter()
                    .map(|&t| cop_mm(limbs[h], t - strikes[h], ORIGINS_M[h]))
                    .collect();
                columns.push((format!("{name}_grf_y_n"), y));
                columns.push((format!("{name}_grf_z_n"), z));
                columns.push((format!("{name}_cop_y_mm"), c));
            }
        }
    }
    columns
}

/// Each limb's landmarks along the runway and up, mm, with noise on each coordinate.
pub(super) fn marker_columns(
    params: &SynthParams,
    times: &Times,
    limbs: [&Limb; 2],
    rng: &mut ChaCha8Rng,
) -> Vec<(String, Vec<f64>)> {
    let marker_noise =
        Normal::new(0.0, params.marker_noise_mm.max(1e-300)).expect("finite positive sd");
    let total = times.time.len();
    let mut columns = Vec::new();
    for (limb, origin, strike) in [
        (limbs[0], ORIGINS_M[0], times.fore_strike_s),
        (limbs[1], ORIGINS_M[1], times.hind_strike_s),
    ] {
        let frames: Vec<Vec<Vec2>> = times
            .time
            .iter()
            .map(|&t| limb.landmarks(t - strike))
            .collect();
        for (k, name) in limb.landmark_names.iter().enumerate() {
            let mut y = Vec::with_capacity(total);
            let mut z = Vec::with_capacity(total);
            for f in &frames {
                let mut yy = (origin + f[k].x) * 1000.0;
                let mut zz = f[k].y * 1000.0;
                if params.marker_noise_mm > 0.0 {
                    yy += marker_noise.sample(rng);
                    zz += marker_noise.sample(rng);
                }
                y.push(yy);
                z.push(zz);
            }
            columns.push((format!("{name}_y_mm"), y));
            columns.push((format!("{name}_z_mm"), z));
        }
    }
    columns
}

/// The back sensors: the model's back force `back_n` (one stride of `n` samples from the
/// fore's strike), periodic over the recording, with noise, split unevenly.
pub(super) fn sensor_columns(
    params: &SynthParams,
    back_n: &[f64],
    times: &Times,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<(String, Vec<f64>)> {
    let noise = Normal::new(0.0, params.noise_n.max(1e-300)).expect("finite positive sd");
    let area_factor = 32.0 / std::f64::consts::PI;
    let (total, fore_strike_i) = (times.time.len(), times.fore_strike_i);
    let mut sensors: [Vec<f64>; 4] = std::array::from_fn(|_| Vec::with_capacity(total));
    for i in 0..total {
        let k = (i + n * (1 + fore_strike_i / n) - fore_strike_i) % n;
        let mut total_force = back_n[k] * params.sensor_gain;
        if params.noise_n > 0.0 {
            total_force += noise.sample(rng);
        }
        for (s, share) in sensors.iter_mut().zip(SENSOR_SHARE) {
            s.push(total_force * share / area_factor);
        }
    }
    sensors
        .into_iter()
        .enumerate()
        .map(|(j, s)| (format!("back_s{}_n", j + 1), s))
        .collect()
}
