//! The demo set loaded into an empty database: the thesis's seven horses with synthetic
//! trials, clearly marked as demo data.
//!
//! Owns the choice of demo horses (Table 1 of the thesis, [`THESIS_HORSES`]) and of the
//! synthetic trials made for them ([`crate::synth`]): two walk trials per horse, the left
//! side under the thesis's 12 kg load with back sensors (so the back model is fitted) and
//! the right side unloaded without sensors (so the breed-mean coefficients are used). The
//! lame thoroughbred (H3) loads its right limbs less: see [`LAME_LEFT_GRF_SCALE`] and
//! [`LAME_RIGHT_GRF_SCALE`]. Everything is deterministic (fixed seeds).

use crate::ingest::Side;
use crate::model::reference::{ThesisHorse, THESIS_HORSES};
use crate::synth::{generate, Platforms, SynthParams};

/// One demo horse and its trials.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoHorse {
    pub name: String,
    pub breed: String,
    pub mass_kg: f64,
    pub height_m: f64,
    pub age_years: f64,
    pub sex: String,
    pub notes: String,
    pub trials: Vec<DemoTrial>,
}

/// One demo trial: a CSV upload (with its `#` synthetic note) and its metadata fields.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoTrial {
    pub file_name: String,
    pub csv: String,
    pub metadata: Vec<(String, String)>,
}

/// What every demo horse's notes say first.
pub const DEMO_NOTE: &str =
    "DEMO DATA: synthetic trials made by horseback synth from the thesis's figures; not measurements";

/// GRF scale of the lame thoroughbred's left (loaded) side trials.
///
/// The thesis gives TB H3's peak vertical GRFs as fore 6.6 N/kg and hind 5.0 N/kg, and
/// says that it "load\[s\] left limbs more due to lame on right". The synthetic trials take
/// their peaks from the breed's walk figures ([`crate::model::reference::breed_gait`]:
/// thoroughbred fore 6.3, hind 4.2 N/kg) times one `grf_scale` for both limbs, so only one
/// of the two thesis figures can be met: 6.6 / 6.3 ≈ 1.048 gives the fore peak (the one the
/// symmetry index uses); the hind peak then is ≈ 4.4 N/kg rather than 5.0.
pub const LAME_LEFT_GRF_SCALE: f64 = 1.048;

/// GRF scale of the lame thoroughbred's right (lame, unloaded) side trials.
///
/// The thesis gives no figure for the right side. 0.924 makes the right peaks 0.882 of
/// the left ones, a symmetry index `SI = |L − R| / (0.5 (L + R)) · 100 % ≈ 12.6 %`
/// (docs/model.md#profile-metrics): about two and a half times the 5 % soundness threshold, so the horse is
/// clearly flagged, yet a mild lameness, as the thesis's "slightly lame" describes. The
/// synthetic peaks vary by ±2 % per trial (seeded), so the demo's SI lies within about
/// 9–17 %.
pub const LAME_RIGHT_GRF_SCALE: f64 = 0.924;

/// Back-force noise of the demo trials, N (standard deviation).
const NOISE_N: f64 = 2.0;
/// Marker noise of the demo trials, mm (standard deviation).
const MARKER_NOISE_MM: f64 = 0.5;
/// GRF noise of the demo trials, N (standard deviation, per component).
const GRF_NOISE_N: f64 = 2.0;
/// First seed; each trial's seed is `SEED_BASE + 10 · horse index + side (0 left, 1 right)`.
const SEED_BASE: u64 = 7100;

/// The thesis's short breed label for names (`TB`, `QH`, `PF`); other breeds: initials.
fn short_label(h: &ThesisHorse) -> String {
    match h.breed {
        "Thoroughbred" => "TB".to_string(),
        "Quarter Horse" => "QH".to_string(),
        "Paso Fino" => "PF".to_string(),
        other => other
            .split_whitespace()
            .flat_map(|w| w.chars().next())
            .flat_map(char::to_uppercase)
            .collect(),
    }
}

fn trial(index: usize, h: &ThesisHorse, side: Side) -> DemoTrial {
    let side_index = match side {
        Side::Left => 0,
        Side::Right => 1,
    };
    let seed = SEED_BASE + 10 * index as u64 + side_index;
    let sensors = side == Side::Left;
    let mut p = SynthParams::new(seed, h.breed, h.mass_kg);
    p.coefficients = Some(h.coefficients);
    p.noise_n = NOISE_N;
    p.marker_noise_mm = MARKER_NOISE_MM;
    p.grf_noise_n = GRF_NOISE_N;
    p.sample_rate_hz = 200.0;
    p.platforms = Platforms::Single;
    p.side = side;
    p.sensors = sensors;
    p.grf_scale = match (h.sound, side) {
        (true, _) => 1.0,
        (false, Side::Left) => LAME_LEFT_GRF_SCALE,
        (false, Side::Right) => LAME_RIGHT_GRF_SCALE,
    };
    let t = generate(&p).expect("the thesis's horses are within the synthesiser's bounds");
    let mut metadata: Vec<(String, String)> = t
        .metadata()
        .into_iter()
        .filter(|(k, _)| k != "notes")
        .collect();
    if !sensors {
        metadata.push(("condition".to_string(), "unloaded".to_string()));
    }
    metadata.push((
        "notes".to_string(),
        format!("DEMO DATA: synthetic trial (horseback synth, seed {seed}); not a measurement"),
    ));
    let label = short_label(h);
    DemoTrial {
        file_name: format!(
            "demo_{}_{}_{}_{}.csv",
            label.to_ascii_lowercase(),
            h.label.to_ascii_lowercase(),
            side,
            if sensors { "loaded" } else { "unloaded" }
        ),
        csv: t.to_csv(),
        metadata,
    }
}

fn horse(index: usize, h: &ThesisHorse) -> DemoHorse {
    let mut notes = format!(
        "{DEMO_NOTE}. Thesis {} {} (Table 1); back-model coefficients of Table 3.",
        h.breed.to_lowercase(),
        h.label
    );
    if !h.sound {
        notes.push_str(&format!(
            " Slightly lame on the right in the thesis: the synthetic right-side GRFs are scaled by {LAME_RIGHT_GRF_SCALE} and the left by {LAME_LEFT_GRF_SCALE} (symmetry index about 12.6%)."
        ));
    }
    DemoHorse {
        name: format!(
            "Demo {} {} (thesis {} {})",
            short_label(h),
            h.label,
            h.breed.to_lowercase(),
            h.label
        ),
        breed: h.breed.to_string(),
        mass_kg: h.mass_kg,
        height_m: h.height_m,
        age_years: h.age_years,
        sex: h.sex.to_string(),
        notes,
        trials: vec![trial(index, h, Side::Left), trial(index, h, Side::Right)],
    }
}

/// The demo set; deterministic.
pub fn demo_set() -> Vec<DemoHorse> {
    THESIS_HORSES
        .iter()
        .enumerate()
        .map(|(i, h)| horse(i, h))
        .collect()
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::ingest::{parse_csv, IngestOptions};
    use crate::model::metrics::symmetry_index_pct;
    use crate::pipeline::{process, ProcessOptions, TrialResult};

    fn run(t: &DemoTrial, mass_kg: f64) -> TrialResult {
        let metadata: BTreeMap<String, String> = t.metadata.iter().cloned().collect();
        let trial = parse_csv(t.csv.as_bytes(), &metadata, &IngestOptions::default())
            .unwrap_or_else(|e| panic!("{} does not parse: {e}", t.file_name));
        process(&trial, &ProcessOptions::new(mass_kg))
            .unwrap_or_else(|e| panic!("{} does not process: {e}", t.file_name))
    }

    fn side_of(t: &DemoTrial) -> Option<&str> {
        t.metadata
            .iter()
            .find(|(k, _)| k == "side")
            .map(|(_, v)| v.as_str())
    }

    fn trial_on<'a>(h: &'a DemoHorse, side: &str) -> &'a DemoTrial {
        h.trials
            .iter()
            .find(|t| side_of(t) == Some(side))
            .expect("every demo horse has both sides")
    }

    #[test]
    fn the_demo_set_is_the_thesis_seven_horses_of_table_1() {
        let set = demo_set();
        assert_eq!(set.len(), 7);
        // Table 1 of the thesis, typed independently of reference.rs.
        let table1 = [
            ("Thoroughbred", "H1", 576.0, 1.70, 9.0, "mare"),
            ("Thoroughbred", "H2", 535.0, 1.85, 4.0, "gelding"),
            ("Thoroughbred", "H3", 431.0, 1.67, 4.0, "gelding"),
            ("Quarter Horse", "H1", 454.0, 1.50, 18.0, "gelding"),
            ("Quarter Horse", "H2", 541.0, 1.42, 10.0, "gelding"),
            ("Quarter Horse", "H3", 513.0, 1.50, 11.0, "gelding"),
            ("Paso Fino", "H1", 368.0, 1.29, 13.0, "gelding"),
        ];
        for (h, (breed, label, mass, height, age, sex)) in set.iter().zip(table1) {
            assert_eq!(h.breed, breed);
            assert_eq!(h.mass_kg, mass);
            assert_eq!(h.height_m, height);
            assert_eq!(h.age_years, age);
            assert_eq!(h.sex, sex);
            assert!(h.name.starts_with("Demo "), "{}", h.name);
            assert!(
                h.name
                    .contains(&format!("(thesis {} {label})", breed.to_lowercase())),
                "{}",
                h.name
            );
            assert!(h.notes.starts_with(DEMO_NOTE), "{}", h.notes);
        }
        assert_eq!(set[0].name, "Demo TB H1 (thesis thoroughbred H1)");
        assert_eq!(set[6].name, "Demo PF H1 (thesis paso fino H1)");
    }

    #[test]
    fn every_horse_has_a_left_and_a_right_trial_and_one_with_back_sensors() {
        for h in demo_set() {
            assert_eq!(side_of(trial_on(&h, "left")), Some("left"));
            assert_eq!(side_of(trial_on(&h, "right")), Some("right"));
            let header_has_sensors = |t: &DemoTrial| {
                t.csv
                    .lines()
                    .find(|l| !l.starts_with('#'))
                    .is_some_and(|header| header.split(',').any(|c| c == "back_s1_n"))
            };
            assert!(
                h.trials.iter().any(header_has_sensors),
                "{} has no trial with back sensors",
                h.name
            );
            for t in &h.trials {
                assert!(
                    t.csv.starts_with("# SYNTHETIC"),
                    "{} must say it is synthetic",
                    t.file_name
                );
                assert!(t
                    .metadata
                    .iter()
                    .any(|(k, v)| k == "notes" && v.starts_with("DEMO DATA")));
            }
        }
    }

    #[test]
    fn every_demo_trial_parses_and_processes_and_loaded_ones_are_fitted() {
        for h in demo_set() {
            for t in &h.trials {
                let r = run(t, h.mass_kg);
                let has_sensors = t.csv.contains("back_s1_n");
                assert_eq!(r.fit.is_some(), has_sensors, "{}", t.file_name);
            }
        }
    }

    #[test]
    fn the_lame_thoroughbred_is_asymmetric_and_the_sound_horses_are_not() {
        let set = demo_set();
        let si = |h: &DemoHorse| {
            let left = run(trial_on(h, "left"), h.mass_kg).peaks.fore_grf_z_n;
            let right = run(trial_on(h, "right"), h.mass_kg).peaks.fore_grf_z_n;
            symmetry_index_pct(left, right).expect("both peaks positive")
        };
        let lame = set
            .iter()
            .find(|h| h.breed == "Thoroughbred" && h.mass_kg == 431.0)
            .expect("TB H3");
        let lame_si = si(lame);
        assert!(
            lame_si > 5.0,
            "lame TB H3: SI {lame_si:.1}% should exceed the 5% threshold"
        );
        // The intended size (doc of LAME_RIGHT_GRF_SCALE): 12.6% ± the ±2% per-trial spread.
        assert!(
            (8.0..18.0).contains(&lame_si),
            "lame TB H3: SI {lame_si:.1}%"
        );
        for sound in set.iter().filter(|h| h.mass_kg != 431.0) {
            let sound_si = si(sound);
            assert!(
                sound_si < 5.0,
                "{}: SI {sound_si:.1}% should be below 5%",
                sound.name
            );
        }
    }

    #[test]
    fn the_lame_horse_left_fore_peak_is_the_thesis_6_6_n_per_kg() {
        // Thesis: TB H3 peak fore GRF 6.6 N/kg; synthetic peaks vary ±2% per trial.
        let set = demo_set();
        let lame = &set[2];
        let left = run(trial_on(lame, "left"), lame.mass_kg).peaks.fore_grf_z_n / lame.mass_kg;
        assert!(
            (6.6 * 0.97..6.6 * 1.03).contains(&left),
            "left fore peak {left:.2} N/kg"
        );
    }

    #[test]
    fn the_demo_set_is_deterministic() {
        assert_eq!(demo_set(), demo_set());
    }
}
