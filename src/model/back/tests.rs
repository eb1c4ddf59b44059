//! The back model's solution, back force and weight anchor against hand sums, the
//! continuous solution and the thesis's numbers.

use super::periodic::{weights, weights_closed, weights_series, SERIES_BELOW_Z};
use super::*;
use approx::assert_relative_eq;
use std::f64::consts::PI;

#[test]
fn anchor_moves_the_stride_mean_to_the_load_weight_and_keeps_the_shape() {
    // [1, 2, 3, 6]: mean 3; anchored at 117.68 N → each sample + 114.68.
    let mut v = vec![1.0, 2.0, 3.0, 6.0];
    anchor(&mut v, 117.68);
    for (a, b) in v.iter().zip([115.68, 116.68, 117.68, 120.68]) {
        assert_relative_eq!(*a, b, epsilon = 1e-12);
    }
    let mut empty: Vec<f64> = Vec::new();
    anchor(&mut empty, 100.0);
    assert!(empty.is_empty());
}

#[test]
fn load_weight_uses_standard_gravity() {
    assert_relative_eq!(load_weight_n(12.0), 12.0 * 9.80665, epsilon = 1e-12);
}

#[test]
fn the_thesis_model_is_the_raw_back_force_and_the_anchored_one_averages_the_weight() {
    let f1 = stride_input(200);
    let f2: Vec<f64> = f1.iter().rev().map(|v| 0.6 * v + 30.0).collect();
    // Quarter horse H3 (Table 3): its Ks2 = 73 N/m gives a low thesis mean.
    let c = crate::model::reference::THESIS_HORSES[5].coefficients;
    let thesis = back_force(&f1, &f2, &c, 200.0);
    assert_eq!(
        model_back_force(&f1, &f2, &c, 200.0, BackModel::Thesis, 12.0),
        thesis
    );
    let a = model_back_force(&f1, &f2, &c, 200.0, BackModel::Anchored, 12.0);
    assert_relative_eq!(mean(&a.back_force_n), 12.0 * 9.80665, max_relative = 1e-12);
    let shift = a.back_force_n[0] - thesis.back_force_n[0];
    for i in 0..200 {
        assert_relative_eq!(
            a.back_force_n[i] - thesis.back_force_n[i],
            shift,
            epsilon = 1e-9
        );
        assert_eq!(a.peak_to_low_n[i], thesis.peak_to_low_n[i]);
        assert_relative_eq!(
            a.back_force_n[i],
            a.offset_n[i] + a.peak_to_low_n[i],
            max_relative = 1e-12
        );
    }
}

#[test]
fn back_model_json_names_and_default() {
    assert_eq!(BackModel::default(), BackModel::Anchored);
    assert_eq!(
        serde_json::to_string(&BackModel::Thesis).unwrap(),
        "\"thesis\""
    );
    assert_eq!(
        serde_json::from_str::<BackModel>("\"anchored\"").unwrap(),
        BackModel::Anchored
    );
    assert!(serde_json::from_str::<BackModel>("\"fixed\"").is_err());
    assert_eq!(BackModel::parse(" Thesis "), Some(BackModel::Thesis));
    assert_eq!(BackModel::parse("x"), None);
}

/// A stride-like input: a positive double hump plus a swing value and a ripple.
fn stride_input(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            let stance = if t < 0.625 {
                let u = t / 0.625;
                (PI * u).sin() * (1.0 + 0.4 * (3.0 * PI * u).sin().abs())
            } else {
                0.0
            };
            100.0 + 3000.0 * stance + 50.0 * (2.0 * PI * 5.0 * t).cos()
        })
        .collect()
}

/// Independent brute force: RK4 on `b x' + k x = f_lin(t)` with `sub` steps per
/// sample, many strides from rest until periodic.
fn brute_force(f: &[f64], k: f64, b: f64, fs: f64, sub: usize) -> Vec<f64> {
    let n = f.len();
    let h = 1.0 / fs;
    let dt = h / sub as f64;
    let rhs = |x: f64, fv: f64| (fv - k * x) / b;
    let mut x = 0.0;
    let mut out = vec![0.0; n];
    for _cycle in 0..10_000 {
        let start = x;
        for i in 0..n {
            out[i] = x;
            let (fa, fb) = (f[i], f[(i + 1) % n]);
            let lin = |s: f64| fa + (fb - fa) * s / h;
            for j in 0..sub {
                let s = j as f64 * dt;
                let k1 = rhs(x, lin(s));
                let k2 = rhs(x + 0.5 * dt * k1, lin(s + 0.5 * dt));
                let k3 = rhs(x + 0.5 * dt * k2, lin(s + 0.5 * dt));
                let k4 = rhs(x + dt * k3, lin(s + dt));
                x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
        }
        if (x - start).abs() <= 1e-13 * x.abs().max(1e-300) {
            break;
        }
    }
    out
}

fn max_rel_err(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn foh_solution_matches_rk4_time_stepping_across_the_stiffness_range() {
    let fs = 200.0;
    let f = stride_input(220);
    // k/b from 1/s to 80000/s; RK4 sub-steps keep k/b·dt ≤ 0.005, where RK4's
    // local error (k/b·dt)⁵/120 accumulates to well below 1e-9.
    for &(k, b) in &[
        (10.0f64, 10.0f64),
        (131.0, 0.8),
        (225.0, 5.3),
        (800.0, 0.01),
        (200.0, 0.01),
        (100.0, 0.5),
    ] {
        let sub = ((k / b / fs / 0.005).ceil() as usize).max(20);
        let x = spring_damper_periodic(&f, k, b, fs);
        let xr = brute_force(&f, k, b, fs, sub);
        let err = max_rel_err(&x, &xr);
        assert!(err < 1e-9, "k={k} b={b}: relative error {err:e}");
    }
}

#[test]
fn constant_force_gives_the_static_deflection_f_over_k() {
    for &(k, b) in &[(10.0, 10.0), (800.0, 0.01), (150.0, 1.0), (1e-3, 1e3)] {
        let x = spring_damper_periodic(&[250.0; 37], k, b, 200.0);
        for v in x {
            assert_relative_eq!(v, 250.0 / k, max_relative = 1e-12);
        }
    }
}

#[test]
fn sinusoid_gives_amplitude_one_over_sqrt_k2_plus_b2w2_and_phase_atan_bw_over_k() {
    // f = sin(ωt), ω = 2π/T. The linear interpolation of the samples differs from the
    // sinusoid by at most (ωh)²/8, and the filter's L1 gain is 1/k, so
    // |x − x_exact| ≤ (ωh)²/(8k).
    let n = 2048;
    let fs = 1000.0;
    let w = 2.0 * PI * fs / n as f64;
    let h = 1.0 / fs;
    let f: Vec<f64> = (0..n).map(|i| (w * i as f64 * h).sin()).collect();
    for &(k, b) in &[(10.0, 10.0), (100.0, 1.0), (800.0, 0.01), (50.0, 3.0)] {
        let x = spring_damper_periodic(&f, k, b, fs);
        let amp = 1.0 / (k * k + (b * w).powi(2)).sqrt();
        let phase = (b * w / k).atan();
        let bound = (w * h).powi(2) / (8.0 * k);
        for (i, v) in x.iter().enumerate() {
            let exact = amp * (w * i as f64 * h - phase).sin();
            assert!(
                (v - exact).abs() <= bound,
                "k={k} b={b} i={i}: {v} vs {exact}, bound {bound:e}"
            );
        }
        // The bound must be tight enough to see a wrong phase or amplitude.
        assert!(bound < 0.01 * amp);
    }
}

#[test]
fn small_and_large_z_weights_agree_across_the_series_switch() {
    // At the switch the two formulas must agree (closed forms: p0(1) = 1 − 2/e,
    // p1(1) = 1/e, q0(1) = 1/e − p0(1)).
    let z = SERIES_BELOW_Z;
    let (s0, s1, sq) = weights_series(z);
    let (c0, c1, cq) = weights_closed(z, (-z).exp());
    let e1 = (-1.0f64).exp();
    assert_relative_eq!(s0, 1.0 - 2.0 * e1, max_relative = 1e-14);
    assert_relative_eq!(s1, e1, max_relative = 1e-14);
    assert_relative_eq!(sq, 3.0 * e1 - 1.0, max_relative = 1e-13);
    assert_relative_eq!(s0, c0, max_relative = 1e-14);
    assert_relative_eq!(s1, c1, max_relative = 1e-14);
    assert_relative_eq!(sq, cq, max_relative = 1e-13);
    // Leading terms for tiny z: p0 ≈ z/2, p1 ≈ z/2, q0 ≈ z/2.
    let t = weights(1e-9, 10);
    assert_relative_eq!(t.p0, 0.5e-9, max_relative = 1e-8);
    assert_relative_eq!(t.p1, 0.5e-9, max_relative = 1e-8);
    assert_relative_eq!(t.q0, 0.5e-9, max_relative = 1e-8);
}

#[test]
fn derivatives_match_central_differences() {
    let f = stride_input(60);
    for &(k, b) in &[(131.0, 0.8), (10.0, 10.0), (800.0, 0.01), (100.0, 0.3)] {
        let n = f.len();
        let (mut x, mut dk, mut db) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        periodic_with_derivative(&f, k, b, 200.0, &mut x, &mut dk, &mut db);
        let eps: f64 = 1e-6;
        let xk1 = spring_damper_periodic(&f, k * eps.exp(), b, 200.0);
        let xk0 = spring_damper_periodic(&f, k * (-eps).exp(), b, 200.0);
        let xb1 = spring_damper_periodic(&f, k, b * eps.exp(), 200.0);
        let xb0 = spring_damper_periodic(&f, k, b * (-eps).exp(), 200.0);
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            let nk = (xk1[i] - xk0[i]) / (2.0 * eps);
            let nb = (xb1[i] - xb0[i]) / (2.0 * eps);
            assert!((dk[i] - nk).abs() < 1e-7 * scale, "k={k} b={b} i={i}");
            assert!((db[i] - nb).abs() < 1e-7 * scale, "k={k} b={b} i={i}");
        }
    }
}

#[test]
fn four_lane_solver_equals_four_single_solves() {
    let f = stride_input(83);
    let inputs: [Vec<f64>; 4] =
        std::array::from_fn(|s| f.iter().map(|v| v * (s as f64 + 1.0) - 50.0).collect());
    let params = [(131.0, 0.8), (10.0, 10.0), (800.0, 0.01), (34.0, 0.9)];
    let n = f.len();
    let mut out: [[Vec<f64>; 3]; 4] =
        std::array::from_fn(|_| [vec![0.0; n], vec![0.0; n], vec![0.0; n]]);
    periodic4_with_derivative(&inputs, params, 200.0, &mut out);
    for s in 0..4 {
        let (mut x, mut dk, mut db) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        periodic_with_derivative(
            &inputs[s],
            params[s].0,
            params[s].1,
            200.0,
            &mut x,
            &mut dk,
            &mut db,
        );
        for i in 0..n {
            assert_relative_eq!(out[s][0][i], x[i], max_relative = 1e-12, epsilon = 1e-12);
            assert_relative_eq!(out[s][1][i], dk[i], max_relative = 1e-12, epsilon = 1e-12);
            assert_relative_eq!(out[s][2][i], db[i], max_relative = 1e-12, epsilon = 1e-12);
        }
    }
}

#[test]
fn half_stride_delay_even_length_shifts_by_half() {
    // N = 4: right[n] = left[(n − 2) mod 4].
    assert_eq!(
        half_stride_delay(&[1.0, 2.0, 3.0, 4.0]),
        vec![3.0, 4.0, 1.0, 2.0]
    );
    // N = 6: right[0] = left[3], right[1] = left[4], …
    assert_eq!(
        half_stride_delay(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]),
        vec![3.0, 4.0, 5.0, 0.0, 1.0, 2.0]
    );
}

#[test]
fn half_stride_delay_odd_length_averages_the_two_neighbours() {
    // N = 5: right[n] = (left[(n−2) mod 5] + left[(n−3) mod 5]) / 2.
    // right[0] = (left[3] + left[2])/2 = (30+20)/2 = 25
    // right[1] = (left[4] + left[3])/2 = 35, right[2] = (left[0] + left[4])/2 = 20,
    // right[3] = (left[1] + left[0])/2 = 5,  right[4] = (left[2] + left[1])/2 = 15.
    assert_eq!(
        half_stride_delay(&[0.0, 10.0, 20.0, 30.0, 40.0]),
        vec![25.0, 35.0, 20.0, 5.0, 15.0]
    );
    // N = 3: right[n] = (left[(n−1) mod 3] + left[(n−2) mod 3]) / 2.
    assert_eq!(half_stride_delay(&[2.0, 4.0, 8.0]), vec![6.0, 5.0, 3.0]);
    assert_eq!(half_stride_delay(&[7.0]), vec![7.0]);
    assert!(half_stride_delay(&[]).is_empty());
}

#[test]
fn back_force_by_hand_with_constant_inputs_per_half_stride() {
    // Tiny dampers (b tiny, k/b·h huge) make H(f) ≈ f/k sample by sample
    // (p1 → 1, p0 → 0, e^{−z} → 0): x[n+1] = f[n+1]/k.
    // f1 = [100, 300, 500, 700] → f1r = [500, 700, 100, 300]
    // f2 = [40, 0, 80, 20]      → f2r = [80, 20, 40, 0]
    // ks1 = 10: H(f1) − H(f1r) = [−40, −40, 40, 40] → x_f = 40 everywhere.
    // kh1 = 4: H(f2) − H(f2r) = [−10, −5, 10, 5] → x_h = [10, 5, 10, 5].
    // f_pl = [30, 35, 30, 35].
    // ks2 = 20: (f1 + f1r)/20 = [30, 50, 30, 50]; kh2 = 8: (f2 + f2r)/8 = [15, 2.5, 15, 2.5].
    // f_off = [45, 52.5, 45, 52.5]; back = [75, 87.5, 75, 87.5].
    let c = Coefficients {
        ks1: 10.0,
        bs1: 1e-9,
        kh1: 4.0,
        bh1: 1e-9,
        ks2: 20.0,
        bs2: 1e-9,
        kh2: 8.0,
        bh2: 1e-9,
    };
    let bf = back_force(
        &[100.0, 300.0, 500.0, 700.0],
        &[40.0, 0.0, 80.0, 20.0],
        &c,
        200.0,
    );
    let close = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .for_each(|(x, y)| assert_relative_eq!(x, y, max_relative = 1e-6))
    };
    close(&bf.peak_to_low_n, &[30.0, 35.0, 30.0, 35.0]);
    close(&bf.offset_n, &[45.0, 52.5, 45.0, 52.5]);
    close(&bf.back_force_n, &[75.0, 87.5, 75.0, 87.5]);
}

#[test]
fn back_force_equals_the_sum_of_the_eight_spring_damper_terms() {
    // Compute the thesis's formula literally (eight H's) and compare with the
    // linearity shortcut.
    let n = 51; // odd: exercises the averaged half-stride delay too
    let f1 = stride_input(n);
    let f2: Vec<f64> = f1.iter().rev().map(|v| 0.7 * v + 10.0).collect();
    let c = crate::model::reference::THESIS_HORSES[0].coefficients;
    let fs = 200.0;
    let (f1r, f2r) = (half_stride_delay(&f1), half_stride_delay(&f2));
    let h = |f: &[f64], k, b| spring_damper_periodic(f, k, b, fs);
    let (a, b) = (h(&f1, c.ks1, c.bs1), h(&f1r, c.ks1, c.bs1));
    let (p, q) = (h(&f2, c.kh1, c.bh1), h(&f2r, c.kh1, c.bh1));
    let (o1, o2) = (h(&f1, c.ks2, c.bs2), h(&f1r, c.ks2, c.bs2));
    let (o3, o4) = (h(&f2, c.kh2, c.bh2), h(&f2r, c.kh2, c.bh2));
    let bf = back_force(&f1, &f2, &c, fs);
    for i in 0..n {
        let xf = (a[i] - b[i]).abs();
        let xh = (p[i] - q[i]).abs();
        let off = o1[i] + o2[i] + o3[i] + o4[i];
        assert_relative_eq!(bf.offset_n[i], off, max_relative = 1e-12);
        assert_relative_eq!(
            bf.back_force_n[i],
            off + (xf - xh).abs(),
            max_relative = 1e-12
        );
    }
}
