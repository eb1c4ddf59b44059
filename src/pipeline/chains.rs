//! Inverse dynamics of one limb chain over its analysed stride window: each segment scaled
//! to the horse and its motion from the filtered markers, the GRF at the centre of
//! pressure (else the toe, else the coffin joint), and the joints' loads as series
//! (docs/model.md#inverse-dynamics).

use super::hooves::HoofForces;
use super::{JointSeries, ProcessError, ProcessOptions, SegmentInfo};
use crate::ingest::Trial;
use crate::model::invdyn::{solve_chain, JointLoads};
use crate::model::kinematics::segment_motion;
use crate::model::segments::{com_position, rms_length, scale, Chain};
use crate::model::Vec2;

/// Inverse dynamics of one chain over its analysed stride window.
pub(super) fn chain_loads(
    trial: &Trial,
    opts: &ProcessOptions,
    markers: &std::collections::BTreeMap<String, Vec<Vec2>>,
    chain: Chain,
    forces: &HoofForces,
    w: &std::ops::Range<usize>,
    segments_out: &mut Vec<SegmentInfo>,
) -> Result<Vec<JointLoads>, ProcessError> {
    let fs = trial.sample_rate_hz;
    let defs: Vec<_> = opts.segment_table.chain(chain).collect();
    let get = |name: &str| {
        markers.get(name).ok_or_else(|| {
            ProcessError::Unusable(format!(
                "marker `{name}` is missing (columns `{name}_y_mm`, `{name}_z_mm`)"
            ))
        })
    };
    let mut motions = Vec::with_capacity(defs.len());
    for def in &defs {
        let d = get(&def.distal)?;
        let p = get(&def.proximal)?;
        let length = rms_length(&d[w.clone()], &p[w.clone()]).expect("window is not empty");
        let seg = scale(def, opts.body_mass_kg, length);
        let com: Vec<Vec2> = d
            .iter()
            .zip(p)
            .map(|(&dd, &pp)| com_position(seg.com_along, seg.com_perp, dd, pp))
            .collect();
        // Accelerations over the whole trial, then the window: the window's ends are then
        // central differences of filtered data, not one-sided ones.
        let m = segment_motion(
            seg.joint.clone(),
            seg.mass_kg,
            seg.inertia_kgm2,
            d,
            p,
            &com,
            fs,
        );
        motions.push(crate::model::invdyn::SegmentMotion {
            name: m.name,
            mass_kg: m.mass_kg,
            inertia_kgm2: m.inertia_kgm2,
            distal: m.distal[w.clone()].to_vec(),
            proximal: m.proximal[w.clone()].to_vec(),
            com: m.com[w.clone()].to_vec(),
            com_acc: m.com_acc[w.clone()].to_vec(),
            angular_acc: m.angular_acc[w.clone()].to_vec(),
        });
        segments_out.push(SegmentInfo {
            chain,
            name: seg.name.clone(),
            mass_kg: seg.mass_kg,
            length_m: seg.length_m,
            inertia_kgm2: seg.inertia_kgm2,
        });
    }
    let (gy, gz, cop) = match chain {
        Chain::Fore => (&forces.fore_y, &forces.fore_z, &forces.fore_cop_y),
        Chain::Hind => (&forces.hind_y, &forces.hind_z, &forces.hind_cop_y),
    };
    let grf: Vec<Vec2> = w.clone().map(|i| Vec2::new(gy[i], gz[i])).collect();
    let toe = markers.get(&format!("{}_toe", chain.as_str()));
    let distal = get(&defs[0].distal)?;
    let point: Vec<Vec2> = w
        .clone()
        .map(|i| match (cop, toe) {
            (Some(c), _) if gz[i] != 0.0 => Vec2::new(c[i], 0.0),
            (_, Some(t)) => t[i],
            _ => distal[i],
        })
        .collect();
    Ok(solve_chain(&motions, &grf, &point))
}

pub(super) fn top_magnitude(loads: &[JointLoads]) -> Vec<f64> {
    loads
        .last()
        .map(|l| l.force.iter().map(|f| f.norm()).collect())
        .unwrap_or_default()
}

pub(super) fn joint_series(
    chain: Chain,
    l: &JointLoads,
    place: impl Fn(&[f64]) -> Vec<f64>,
) -> JointSeries {
    let fy: Vec<f64> = l.force.iter().map(|f| f.x).collect();
    let fz: Vec<f64> = l.force.iter().map(|f| f.y).collect();
    let fm: Vec<f64> = l.force.iter().map(|f| f.norm()).collect();
    JointSeries {
        chain,
        name: l.name.clone(),
        force_y_n: place(&fy),
        force_z_n: place(&fz),
        force_n: place(&fm),
        moment_nm: place(&l.moment_nm),
    }
}
