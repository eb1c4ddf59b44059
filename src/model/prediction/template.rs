//! The breed template (source 3 of the hierarchy, docs/model.md#predictions): the joint
//! forces of the breed's trials (or all horses' trials), scaled by body mass
//! `M_horse / M_trial_horse`, resampled to a common stride and averaged per horse. The
//! mass-free part is computed once per template ([`Templates`]) and scaled per horse.

use std::collections::BTreeMap;

use super::{mean, HorseData, TrialSummary};
use crate::model::metrics::resample_periodic;
use crate::model::reference::breed_key;

/// Sample rate of the breed template's common stride, Hz.
pub const TEMPLATE_FS_HZ: f64 = 200.0;

/// One stride resampled periodically to `n` samples at phases `i/n`.
fn resample_stride(series: &[f64], n: usize) -> Vec<f64> {
    let mut r = resample_periodic(series, n + 1);
    r.truncate(n);
    r
}

/// One template horse's back-model inputs, scaled to the predicted horse's mass, on the
/// common stride (N).
#[derive(Debug, Clone, PartialEq)]
pub struct TemplateInput {
    pub horse_id: String,
    pub fore_top_force_n: Vec<f64>,
    pub hip_force_n: Vec<f64>,
}

/// The breed template's inputs for a horse of `mass_kg`: per template horse (sorted by
/// id), the mean of its trials' JRFs resampled to `n` samples and scaled by
/// `mass_kg / M_trial_horse`; and the trial ids used.
pub fn template_inputs(
    template: &[(&HorseData, &TrialSummary)],
    mass_kg: f64,
    n: usize,
) -> (Vec<TemplateInput>, Vec<String>) {
    let (per_kg, trials) = inputs_per_kg(template, n);
    (scale_inputs(&per_kg, mass_kg), trials)
}

/// [`template_inputs`] for a horse of 1 kg (N/kg): the mass-free part, which a template
/// computes once for all the horses it predicts.
fn inputs_per_kg(
    template: &[(&HorseData, &TrialSummary)],
    n: usize,
) -> (Vec<TemplateInput>, Vec<String>) {
    let mut per_horse: BTreeMap<&str, (Vec<f64>, Vec<f64>, usize)> = BTreeMap::new();
    let mut trials = Vec::new();
    for (h, t) in template {
        let Some((f1, f2)) = t.jrfs() else { continue };
        let s = 1.0 / h.mass_kg;
        let e = per_horse
            .entry(h.id.as_str())
            .or_insert_with(|| (vec![0.0; n], vec![0.0; n], 0));
        for (acc, v) in e.0.iter_mut().zip(resample_stride(f1, n)) {
            *acc += s * v;
        }
        for (acc, v) in e.1.iter_mut().zip(resample_stride(f2, n)) {
            *acc += s * v;
        }
        e.2 += 1;
        trials.push(t.trial_id.clone());
    }
    let horses = per_horse
        .into_iter()
        .map(|(id, (a, b, k))| {
            let k = k as f64;
            TemplateInput {
                horse_id: id.to_string(),
                fore_top_force_n: a.into_iter().map(|v| v / k).collect(),
                hip_force_n: b.into_iter().map(|v| v / k).collect(),
            }
        })
        .collect();
    (horses, trials)
}

pub(super) fn scale_inputs(per_kg: &[TemplateInput], mass_kg: f64) -> Vec<TemplateInput> {
    let scale = |v: &[f64]| v.iter().map(|x| x * mass_kg).collect();
    per_kg
        .iter()
        .map(|i| TemplateInput {
            horse_id: i.horse_id.clone(),
            fore_top_force_n: scale(&i.fore_top_force_n),
            hip_force_n: scale(&i.hip_force_n),
        })
        .collect()
}

/// One breed template (module docs, source 3): the trials it draws on and, computed on
/// first use, their mass-free inputs on the common stride.
pub(super) struct Template<'a> {
    /// `false`: the all-horses template, for a breed with no trial that has JRFs.
    pub(super) same_breed: bool,
    pub(super) pairs: Vec<(&'a HorseData, &'a TrialSummary)>,
    prepared: std::sync::OnceLock<PreparedTemplate>,
}

pub(super) struct PreparedTemplate {
    /// Samples of the common stride, and its length `n / TEMPLATE_FS_HZ`, s.
    pub(super) n: usize,
    pub(super) stride_s: f64,
    pub(super) per_kg: Vec<TemplateInput>,
    pub(super) trials: Vec<String>,
}

impl Template<'_> {
    pub(super) fn prepared(&self) -> &PreparedTemplate {
        self.prepared.get_or_init(|| {
            let stride_s = mean(self.pairs.iter().map(|(_, t)| t.stride_time_s))
                .expect("a template has trials");
            let n = ((stride_s * TEMPLATE_FS_HZ).round() as usize).max(2);
            let (per_kg, trials) = inputs_per_kg(&self.pairs, n);
            PreparedTemplate {
                n,
                stride_s: n as f64 / TEMPLATE_FS_HZ,
                per_kg,
                trials,
            }
        })
    }
}

/// The breed templates of a population, grouped once (by breed key, and over all horses)
/// so that predicting each of many horses does not search the whole population again.
pub struct Templates<'a> {
    by_breed: std::collections::HashMap<String, Template<'a>>,
    all: Option<Template<'a>>,
}

impl<'a> Templates<'a> {
    /// The templates of `all`: the trials with JRFs of horses with a usable mass.
    pub fn new(all: &'a [HorseData]) -> Self {
        let mut by_breed: std::collections::HashMap<String, Template<'a>> =
            std::collections::HashMap::new();
        let mut every = Vec::new();
        for h in all
            .iter()
            .filter(|h| h.mass_kg > 0.0 && h.mass_kg.is_finite())
        {
            let with_jrfs: Vec<&TrialSummary> =
                h.trials.iter().filter(|t| t.jrfs().is_some()).collect();
            if with_jrfs.is_empty() {
                continue;
            }
            let breed = by_breed
                .entry(breed_key(&h.breed))
                .or_insert_with(|| Template {
                    same_breed: true,
                    pairs: Vec::new(),
                    prepared: std::sync::OnceLock::new(),
                });
            for t in with_jrfs {
                breed.pairs.push((h, t));
                every.push((h, t));
            }
        }
        let all = (!every.is_empty()).then(|| Template {
            same_breed: false,
            pairs: every,
            prepared: std::sync::OnceLock::new(),
        });
        Templates { by_breed, all }
    }

    /// The template for a breed key: the breed's own, else the all-horses one.
    pub(super) fn for_breed(&self, key: &str) -> Option<&Template<'a>> {
        self.by_breed.get(key).or(self.all.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::back::{back_force, Coefficients};
    use crate::model::prediction::test_support::{horse, with_jrfs};

    fn trial(id: &str, stride_time_s: f64, f1: Vec<f64>, f2: Vec<f64>) -> TrialSummary {
        TrialSummary {
            stride_time_s,
            ..with_jrfs(id, f1, f2)
        }
    }

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= tol * y.abs().max(1.0))
    }

    #[test]
    fn inputs_are_scaled_by_mass_and_averaged_per_horse() {
        let a = horse(
            "a",
            "Arab",
            400.0,
            vec![
                trial("a1", 1.0, vec![800.0; 4], vec![400.0; 4]),
                trial("a2", 1.0, vec![1200.0; 4], vec![400.0; 4]),
            ],
        );
        let b = horse(
            "b",
            "Arab",
            500.0,
            vec![trial("b1", 1.0, vec![1000.0; 4], vec![250.0; 4])],
        );
        let pairs = vec![(&b, &b.trials[0]), (&a, &a.trials[0]), (&a, &a.trials[1])];
        let (inputs, trials) = template_inputs(&pairs, 500.0, 3);
        assert_eq!(trials, ["b1", "a1", "a2"]);
        assert_eq!(
            inputs
                .iter()
                .map(|i| i.horse_id.as_str())
                .collect::<Vec<_>>(),
            ["a", "b"]
        );
        // a: 800/400 and 1200/400 N/kg average to 2.5 N/kg, times 500 kg; hip 400/400 · 500.
        assert!(
            close(&inputs[0].fore_top_force_n, &[1250.0; 3], 1e-12),
            "{:?}",
            inputs[0]
        );
        assert!(close(&inputs[0].hip_force_n, &[500.0; 3], 1e-12));
        // b is of the predicted mass: its forces unchanged.
        assert!(close(&inputs[1].fore_top_force_n, &[1000.0; 3], 1e-12));
        assert!(close(&inputs[1].hip_force_n, &[250.0; 3], 1e-12));
    }

    #[test]
    fn one_trial_on_its_own_stride_is_the_trial_times_m_over_m_t() {
        // Resampled to its own length, a stride is itself (phase i/n lands on sample i).
        let f1: Vec<f64> = (0..8).map(|i| 100.0 + 10.0 * i as f64).collect();
        let f2: Vec<f64> = (0..8).map(|i| 50.0 - i as f64).collect();
        let t = horse(
            "t",
            "Arab",
            400.0,
            vec![trial("t1", 1.0, f1.clone(), f2.clone())],
        );
        let (inputs, _) = template_inputs(&[(&t, &t.trials[0])], 600.0, 8);
        let s = 600.0 / 400.0;
        assert!(close(
            &inputs[0].fore_top_force_n,
            &f1.iter().map(|v| s * v).collect::<Vec<_>>(),
            1e-12
        ));
        assert!(close(
            &inputs[0].hip_force_n,
            &f2.iter().map(|v| s * v).collect::<Vec<_>>(),
            1e-12
        ));
    }

    #[test]
    fn mass_scaling_is_the_template_horse_with_its_dampers_divided_by_s() {
        // Module docs: JRFs scaled by s = M/M_t and springs k = s·k_t give
        // b·x' + s·k_t·x = s·f, that is (b/s)·x' + k_t·x = f.
        let (f1, f2) = crate::model::reference::idealised_walk_forces(200);
        let t = crate::model::reference::THESIS_HORSES[0].coefficients;
        let s = 1.3;
        let scaled = Coefficients {
            ks1: s * t.ks1,
            kh1: s * t.kh1,
            ks2: s * t.ks2,
            kh2: s * t.kh2,
            ..t
        };
        let slow = Coefficients {
            bs1: t.bs1 / s,
            bh1: t.bh1 / s,
            bs2: t.bs2 / s,
            bh2: t.bh2 / s,
            ..t
        };
        let sf1: Vec<f64> = f1.iter().map(|v| s * v).collect();
        let sf2: Vec<f64> = f2.iter().map(|v| s * v).collect();
        let heavy = back_force(&sf1, &sf2, &scaled, 200.0).back_force_n;
        let own = back_force(&f1, &f2, &slow, 200.0).back_force_n;
        assert!(close(&heavy, &own, 1e-9));
        // The static part does not change with mass at all: the stride mean of a linear
        // spring-damper's output is mean(f)/k, and mean(s·f)/(s·k) = mean(f)/k, so the
        // offset terms (the linear ones) keep their stride mean.
        let heavy_offset = back_force(&sf1, &sf2, &scaled, 200.0).offset_n;
        let light_offset = back_force(&f1, &f2, &t, 200.0).offset_n;
        let avg = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!((avg(&heavy_offset) - avg(&light_offset)).abs() < 1e-9 * avg(&light_offset).abs());
    }

    #[test]
    fn a_breed_without_trials_falls_back_to_the_all_horses_template() {
        let all = vec![
            horse(
                "a",
                "Arab",
                400.0,
                vec![trial("a1", 1.0, vec![1.0; 4], vec![1.0; 4])],
            ),
            horse(
                "b",
                "Fjord",
                450.0,
                vec![trial("b1", 1.1, vec![1.0; 4], vec![1.0; 4])],
            ),
            horse(
                "c",
                "Arab",
                0.0,
                vec![trial("c1", 5.0, vec![1.0; 4], vec![1.0; 4])],
            ),
        ];
        let templates = Templates::new(&all);
        let arab = templates.for_breed("arab").expect("a template");
        assert!(arab.same_breed);
        // The horse without a mass does not enter.
        assert_eq!(arab.pairs.len(), 1);
        let other = templates.for_breed("paso_fino").expect("all horses");
        assert!(!other.same_breed);
        assert_eq!(other.pairs.len(), 2);
        // The common stride: the trials' mean 1.05 s at 200 Hz, 210 samples.
        let prepared = other.prepared();
        assert_eq!(prepared.n, 210);
        assert!((prepared.stride_s - 1.05).abs() < 1e-12);
        assert!(Templates::new(&[]).for_breed("arab").is_none());
    }
}
