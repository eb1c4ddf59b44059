//! 2D recursive Newton-Euler inverse dynamics for any planar open chain, distal to
//! proximal (docs/model.md#inverse-dynamics).
//!
//! Owns the recursion. For segment `i` (mass `m_i`, moment of inertia `I_i` about its CoM,
//! CoM acceleration `a_i`, angular acceleration `α_i`), with the distal load
//! `(D_i, M_d,i)` and the proximal load `(P_i, M_p,i)` both acting **on** segment `i`:
//!
//! ```text
//! Newton:  P_i + D_i − m_i g ẑ = m_i a_i        ⇒  P_i   = m_i a_i − D_i + m_i g ẑ
//! Euler:   M_p,i + M_d,i + r_d × D_i + r_p × P_i = I_i α_i
//!                                               ⇒  M_p,i = I_i α_i − M_d,i − r_d × D_i − r_p × P_i
//! third law: D_{i+1} = −P_i,  M_d,i+1 = −M_p,i;  D_1 = GRF,  M_d,1 = free moment (0 by default)
//! ```
//!
//! `r_d`, `r_p` run from the CoM to the distal point (for the first segment: to where the
//! GRF acts) and to the proximal point. The Euler equation is taken about the CoM, so gravity
//! has no moment. I checked the specification's equations (docs/model.md#inverse-dynamics) against this derivation: they agree.
//!
//! Frame: lab, `Vec2 = (y, z)`, counter-clockwise positive with `y` to the right and `z`
//! up ([`super::cross2`]). Units: N, N·m, kg, kg·m², m/s², rad/s².

use super::{cross2, Vec2, G_M_S2};

/// One segment's motion over all frames, everything in the lab frame, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentMotion {
    pub name: String,
    pub mass_kg: f64,
    /// Moment of inertia about the CoM, kg·m².
    pub inertia_kgm2: f64,
    pub distal: Vec<Vec2>,
    pub proximal: Vec<Vec2>,
    pub com: Vec<Vec2>,
    /// CoM linear acceleration, m/s².
    pub com_acc: Vec<Vec2>,
    /// Angular acceleration, rad/s², counter-clockwise positive.
    pub angular_acc: Vec<f64>,
}

/// Loads at the proximal joint of one segment: the force on the segment below it, `P_i`
/// (N), and the net moment `M_p,i` (N·m, counter-clockwise positive, acting on segment `i`
/// from the segment above), per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLoads {
    pub name: String,
    pub force: Vec<Vec2>,
    pub moment_nm: Vec<f64>,
}

/// Solve the chain (segments distal to proximal) with `grf` acting on the first segment at
/// `grf_point` (per frame), and no free moment at the distal end (`M_d,1 = 0`, docs/model.md#inverse-dynamics).
/// Returns one [`JointLoads`] per segment, in the chain's order; each is named after its
/// segment (callers rename to joint names as they like).
///
/// The number of frames is the shortest of all the per-frame inputs; callers validate
/// lengths beforehand (the request layer does).
pub fn solve_chain(chain: &[SegmentMotion], grf: &[Vec2], grf_point: &[Vec2]) -> Vec<JointLoads> {
    solve_chain_with_moment(chain, grf, grf_point, None)
}

/// As [`solve_chain`], with an optional free moment `M_d,1` (N·m, counter-clockwise
/// positive, per frame) acting on the first segment together with the GRF, e.g. a force
/// plate's moment about the point given as `grf_point`.
pub fn solve_chain_with_moment(
    chain: &[SegmentMotion],
    grf: &[Vec2],
    grf_point: &[Vec2],
    grf_free_moment_nm: Option<&[f64]>,
) -> Vec<JointLoads> {
    let frames = chain
        .iter()
        .map(|s| {
            s.distal
                .len()
                .min(s.proximal.len())
                .min(s.com.len())
                .min(s.com_acc.len())
                .min(s.angular_acc.len())
        })
        .chain([grf.len(), grf_point.len()])
        .chain(grf_free_moment_nm.map(<[f64]>::len))
        .min()
        .unwrap_or(0);
    let mut out: Vec<JointLoads> = chain
        .iter()
        .map(|s| JointLoads {
            name: s.name.clone(),
            force: Vec::with_capacity(frames),
            moment_nm: Vec::with_capacity(frames),
        })
        .collect();
    for k in 0..frames {
        let mut distal_force = grf[k];
        let mut distal_moment = grf_free_moment_nm.map_or(0.0, |m| m[k]);
        let mut distal_point = grf_point[k];
        for (seg, loads) in chain.iter().zip(out.iter_mut()) {
            let (p, mp) = segment_step(seg, k, distal_force, distal_moment, distal_point);
            loads.force.push(p);
            loads.moment_nm.push(mp);
            distal_force = -p;
            distal_moment = -mp;
            distal_point = seg.proximal[k];
        }
    }
    out
}

/// One segment, one frame: `(P_i, M_p,i)` from the distal load applied at `distal_point`.
fn segment_step(
    seg: &SegmentMotion,
    k: usize,
    d: Vec2,
    md: f64,
    distal_point: Vec2,
) -> (Vec2, f64) {
    let m = seg.mass_kg;
    let p = m * seg.com_acc[k] - d + Vec2::new(0.0, m * G_M_S2);
    let r_d = distal_point - seg.com[k];
    let r_p = seg.proximal[k] - seg.com[k];
    let mp = seg.inertia_kgm2 * seg.angular_acc[k] - md - cross2(r_d, d) - cross2(r_p, p);
    (p, mp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    /// A segment of mass `m` held still for one frame, its distal point, proximal point
    /// and CoM given as `[y, z]`.
    fn static_segment(name: &str, m: f64, [distal, proximal, com]: [[f64; 2]; 3]) -> SegmentMotion {
        let point = |[y, z]: [f64; 2]| vec![Vec2::new(y, z)];
        SegmentMotion {
            name: name.into(),
            mass_kg: m,
            inertia_kgm2: 0.1,
            distal: point(distal),
            proximal: point(proximal),
            com: point(com),
            com_acc: vec![Vec2::zeros()],
            angular_acc: vec![0.0],
        }
    }

    /// Hand-worked: a horizontal two-link arm held still, hanging from a wall at the
    /// origin, pointing +y. Link 1 (distal, the tip) from y=2 to y=1, mass 1 kg, CoM at 1.5;
    /// link 2 from y=1 to y=0, mass 2 kg, CoM at 0.5. No ground force.
    /// Link 1: P = (0, 9.81); moment about its CoM: r_p = (−0.5, 0), r_p × P = −0.5·9.81
    /// ⇒ M_p,1 = +4.905 (the link above must hold it counter-clockwise against gravity's
    /// clockwise turn about the joint at y=1: weight 9.81 N at lever 0.5 m).
    /// Link 2: P = (0, 3·9.81); about the wall, the wall holds 1·9.81·1.5 + 2·9.81·0.5
    /// = 24.525 N·m counter-clockwise.
    #[test]
    fn a_horizontal_cantilever_held_still() {
        let chain = vec![
            static_segment("tip", 1.0, [[2.0, 0.0], [1.0, 0.0], [1.5, 0.0]]),
            static_segment("root", 2.0, [[1.0, 0.0], [0.0, 0.0], [0.5, 0.0]]),
        ];
        let out = solve_chain(&chain, &[Vec2::zeros()], &[Vec2::new(2.0, 0.0)]);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0].name, "tip");
        assert_relative_eq!(out[0].force[0].x, 0.0);
        assert_relative_eq!(out[0].force[0].y, 9.81);
        assert_relative_eq!(out[0].moment_nm[0], 4.905, epsilon = 1e-12);
        assert_relative_eq!(out[1].force[0].y, 3.0 * 9.81, epsilon = 1e-12);
        assert_relative_eq!(out[1].moment_nm[0], 24.525, epsilon = 1e-12);
    }

    /// Hand-worked: a vertical two-link leg standing still on the ground, body weight
    /// 700 N pressing down on top (i.e. the ground pushes 700 N + the legs' weight up).
    /// Foot link from z=0 to z=0.5 (2 kg), thigh link from z=0.5 to z=1 (5 kg). The
    /// GRF (30 N forward, 700+68.67 N up) acts 0.1 m in front of the foot's bottom.
    #[test]
    fn a_vertical_leg_standing_with_an_offset_grf() {
        let g = 9.81;
        let chain = vec![
            static_segment("shank", 2.0, [[0.0, 0.0], [0.0, 0.5], [0.0, 0.25]]),
            static_segment("thigh", 5.0, [[0.0, 0.5], [0.0, 1.0], [0.0, 0.75]]),
        ];
        let grf = Vec2::new(30.0, 700.0 + 7.0 * g);
        let out = solve_chain(&chain, &[grf], &[Vec2::new(0.1, 0.0)]);
        // Knee: P_1 = −GRF + m1 g ẑ.
        assert_relative_eq!(out[0].force[0].x, -30.0, epsilon = 1e-9);
        assert_relative_eq!(out[0].force[0].y, -(700.0 + 5.0 * g), epsilon = 1e-9);
        // Moment balance of the shank about the knee (0, 0.5): the GRF at (0.1, 0) has lever
        // (0.1, −0.5): (0.1)(Fz) − (−0.5)(30) = 0.1·768.67 + 15; weight passes through x=0.
        // So M_p = −(0.1·Fz + 15).
        assert_relative_eq!(out[0].moment_nm[0], -(0.1 * grf.y + 15.0), epsilon = 1e-9);
        // Hip: P_2 = −(700) down on the leg from above, and about the hip (0, 1):
        // GRF lever (0.1, −1): 0.1·Fz + 30.
        assert_relative_eq!(out[1].force[0].y, -700.0, epsilon = 1e-9);
        assert_relative_eq!(out[1].force[0].x, -30.0, epsilon = 1e-9);
        assert_relative_eq!(out[1].moment_nm[0], -(0.1 * grf.y + 30.0), epsilon = 1e-9);
    }

    #[test]
    fn a_free_moment_at_the_distal_end_passes_up_the_chain() {
        let chain = vec![static_segment(
            "a",
            1.0,
            [[0.0, 0.0], [0.0, 1.0], [0.0, 0.5]],
        )];
        let without = solve_chain(&chain, &[Vec2::zeros()], &[Vec2::zeros()]);
        let with =
            solve_chain_with_moment(&chain, &[Vec2::zeros()], &[Vec2::zeros()], Some(&[2.5]));
        assert_relative_eq!(
            with[0].moment_nm[0],
            without[0].moment_nm[0] - 2.5,
            epsilon = 1e-12
        );
    }

    fn vec2() -> impl Strategy<Value = Vec2> {
        (-2.0..2.0f64, -2.0..2.0f64).prop_map(|(a, b)| Vec2::new(a, b))
    }

    fn segment() -> impl Strategy<Value = SegmentMotion> {
        (
            0.1..20.0f64,
            0.001..1.0f64,
            vec2(),
            vec2(),
            vec2(),
            vec2().prop_map(|v| v * 10.0),
            -50.0..50.0f64,
        )
            .prop_map(|(m, i, d, p, c, a, al)| SegmentMotion {
                name: "s".into(),
                mass_kg: m,
                inertia_kgm2: i,
                distal: vec![d],
                proximal: vec![p],
                com: vec![c],
                com_acc: vec![a],
                angular_acc: vec![al],
            })
    }

    proptest! {
        /// docs/model.md#inverse-dynamics: `P_top = Σ m_i (a_i + g ẑ) − GRF`, and the whole chain's moment
        /// balance about the lab origin, derived independently of the recursion:
        /// the external loads on the chain (GRF at its point, free moment, the top load
        /// (P_top, M_top) at the top proximal point, gravity at each CoM) must equal the
        /// rate of change of angular momentum about the origin,
        /// `Σ (I_i α_i + c_i × m_i a_i)`.
        #[test]
        fn whole_chain_force_and_moment_balance(
            chain in prop::collection::vec(segment(), 1..7),
            grf in vec2().prop_map(|v| v * 500.0),
            grf_point in vec2(),
            free in -20.0..20.0f64,
        ) {
            let out = solve_chain_with_moment(&chain, &[grf], &[grf_point], Some(&[free]));
            let top = out.last().expect("chain is non-empty");
            let p_top = top.force[0];
            let m_top = top.moment_nm[0];
            let g = Vec2::new(0.0, G_M_S2);
            let sum: Vec2 = chain.iter().map(|s| s.mass_kg * (s.com_acc[0] + g)).sum();
            let want = sum - grf;
            prop_assert!((p_top - want).norm() < 1e-9 * (1.0 + want.norm()));

            let o_top = chain.last().expect("non-empty").proximal[0];
            let external = cross2(grf_point, grf) + free + cross2(o_top, p_top) + m_top
                + chain.iter().map(|s| cross2(s.com[0], -s.mass_kg * g)).sum::<f64>();
            let dh: f64 = chain.iter()
                .map(|s| s.inertia_kgm2 * s.angular_acc[0] + cross2(s.com[0], s.mass_kg * s.com_acc[0]))
                .sum();
            prop_assert!((external - dh).abs() < 1e-8 * (1.0 + dh.abs() + external.abs()),
                "external {external} vs dH/dt {dh}");
        }
    }
}
