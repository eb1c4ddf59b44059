//! The thesis's published figures, as data: its seven horses (Table 1), their hand-tuned
//! back-model coefficients (Table 3, means) and measured peak back forces under the 12 kg
//! load (Table 2). They seed the synthetic trials and the demo, and give a default
//! coefficient set for a trial that has no back sensors to fit.

use super::back::Coefficients;

/// One horse of the thesis's study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisHorse {
    /// The thesis's label within its breed (`H1`…`H3`).
    pub label: &'static str,
    /// Breed as the thesis names it.
    pub breed: &'static str,
    pub mass_kg: f64,
    pub height_m: f64,
    pub age_years: f64,
    pub sex: &'static str,
    /// Clinically sound; the thesis's thoroughbred H3 was found slightly lame.
    pub sound: bool,
    /// Table 3 means.
    pub coefficients: Coefficients,
    /// Table 2: measured peak back force under the 12 kg load, N.
    pub measured_peak_back_force_n: f64,
    /// The correlation the thesis's hand tuning reached (section 6).
    pub thesis_r: f64,
}

#[allow(
    clippy::too_many_arguments,
    reason = "one argument a coefficient, in the order of the thesis's tables"
)]
const fn c(
    ks1: f64,
    ks2: f64,
    bs1: f64,
    bs2: f64,
    kh1: f64,
    kh2: f64,
    bh1: f64,
    bh2: f64,
) -> Coefficients {
    Coefficients {
        ks1,
        bs1,
        kh1,
        bh1,
        ks2,
        bs2,
        kh2,
        bh2,
    }
}

/// Table 1 (mass, height, age, sex), Table 2 (peak back force) and Table 3 (coefficient
/// means; the table pairs `Ks1, Ks2`, `Bs1, Bs2`, `Kh1, Kh2`, `Bh1, Bh2`). Note: thoroughbred
/// H2's `Bh1` = 10.2 N·s/m lies just outside the thesis's own search range (0.01–10), and
/// the thesis's text gives the paso fino's hind spring as 150 N/m where Table 3 says 160;
/// the table is used.
pub const THESIS_HORSES: [ThesisHorse; 7] = [
    ThesisHorse {
        label: "H1",
        breed: "Thoroughbred",
        mass_kg: 576.0,
        height_m: 1.70,
        age_years: 9.0,
        sex: "mare",
        sound: true,
        coefficients: c(131.0, 34.0, 0.8, 0.9, 225.0, 225.0, 5.3, 8.2),
        measured_peak_back_force_n: 135.0,
        thesis_r: 0.81,
    },
    ThesisHorse {
        label: "H2",
        breed: "Thoroughbred",
        mass_kg: 535.0,
        height_m: 1.85,
        age_years: 4.0,
        sex: "gelding",
        sound: true,
        coefficients: c(122.0, 32.0, 2.5, 1.8, 204.0, 204.0, 10.2, 7.5),
        measured_peak_back_force_n: 137.3,
        thesis_r: 0.80,
    },
    ThesisHorse {
        label: "H3",
        breed: "Thoroughbred",
        mass_kg: 431.0,
        height_m: 1.67,
        age_years: 4.0,
        sex: "gelding",
        sound: false,
        coefficients: c(71.0, 34.0, 1.8, 1.8, 184.0, 184.0, 7.3, 6.1),
        measured_peak_back_force_n: 137.1,
        thesis_r: 0.77,
    },
    ThesisHorse {
        label: "H1",
        breed: "Quarter Horse",
        mass_kg: 454.0,
        height_m: 1.50,
        age_years: 18.0,
        sex: "gelding",
        sound: true,
        coefficients: c(61.5, 31.0, 1.8, 0.9, 138.0, 138.0, 6.2, 6.2),
        measured_peak_back_force_n: 140.0,
        thesis_r: 0.84,
    },
    ThesisHorse {
        label: "H2",
        breed: "Quarter Horse",
        mass_kg: 541.0,
        height_m: 1.42,
        age_years: 10.0,
        sex: "gelding",
        sound: true,
        coefficients: c(92.5, 31.5, 0.8, 1.2, 162.0, 162.0, 7.2, 7.2),
        measured_peak_back_force_n: 143.3,
        thesis_r: 0.86,
    },
    ThesisHorse {
        label: "H3",
        breed: "Quarter Horse",
        mass_kg: 513.0,
        height_m: 1.50,
        age_years: 11.0,
        sex: "gelding",
        sound: true,
        coefficients: c(68.0, 73.0, 1.5, 2.4, 168.0, 168.0, 4.5, 9.4),
        measured_peak_back_force_n: 147.5,
        thesis_r: 0.82,
    },
    ThesisHorse {
        label: "H1",
        breed: "Paso Fino",
        mass_kg: 368.0,
        height_m: 1.29,
        age_years: 13.0,
        sex: "gelding",
        sound: true,
        coefficients: c(51.5, 21.5, 1.5, 1.3, 160.0, 160.0, 6.2, 6.2),
        measured_peak_back_force_n: 153.5,
        thesis_r: 0.75,
    },
];

/// Normalised breed key: lower case, runs of anything but letters and digits become `_`
/// (`"Quarter Horse"` → `quarter_horse`), as docs/api.md#horses stores breeds.
pub fn breed_key(breed: &str) -> String {
    let mut out = String::new();
    for ch in breed.trim().chars() {
        if ch.is_alphanumeric() {
            out.extend(ch.to_lowercase());
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    out.trim_end_matches('_').to_string()
}

/// Element-wise mean of coefficient sets.
pub fn mean_coefficients<'a>(
    sets: impl IntoIterator<Item = &'a Coefficients>,
) -> Option<Coefficients> {
    let mut n = 0.0;
    let mut acc = [0.0; 8];
    for s in sets {
        for (a, v) in acc.iter_mut().zip(s.to_array()) {
            *a += v;
        }
        n += 1.0;
    }
    (n > 0.0).then(|| Coefficients::from_array(acc.map(|a| a / n)))
}

/// The thesis's coefficients for a breed (the mean of its sound horses in Table 3), or
/// the mean of all its sound horses when the breed is not one of the thesis's three.
/// Returns the set and the breed it came from (`None`: all horses).
pub fn thesis_breed_coefficients(breed: Option<&str>) -> (Coefficients, Option<&'static str>) {
    let key = breed.map(breed_key);
    let of_breed: Vec<&ThesisHorse> = THESIS_HORSES
        .iter()
        .filter(|h| h.sound && Some(breed_key(h.breed)) == key)
        .collect();
    if let Some(first) = of_breed.first() {
        let mean = mean_coefficients(of_breed.iter().map(|h| &h.coefficients))
            .expect("non-empty by the check above");
        return (mean, Some(first.breed));
    }
    let all = mean_coefficients(
        THESIS_HORSES
            .iter()
            .filter(|h| h.sound)
            .map(|h| &h.coefficients),
    )
    .expect("the thesis has sound horses");
    (all, None)
}

/// Idealised one-stride back-model inputs for tests and benchmarks (N), `samples` per
/// stride: a 500 kg horse at walk, the fore top force a 62.5%-stance double hump up to
/// ~3500 N over a small swing value (80 N), the hip force up to ~2500 N (swing 60 N) with
/// the hind cycle 0.75 stride later. Not a trial: no kinematics behind it.
pub fn idealised_walk_forces(samples: usize) -> (Vec<f64>, Vec<f64>) {
    use std::f64::consts::PI;
    let hump = |t: f64, peak: f64, swing: f64| {
        let t = t.rem_euclid(1.0);
        if t < 0.625 {
            let u = t / 0.625;
            // Two humps (at ~25% and ~75% of stance) with a dip between them.
            let shape = (PI * u).sin() * (0.75 + 0.25 * (3.0 * PI * u).sin().abs());
            swing + (peak - swing) * shape
        } else {
            swing
        }
    };
    let phase = |i: usize| i as f64 / samples as f64;
    (
        (0..samples).map(|i| hump(phase(i), 3500.0, 80.0)).collect(),
        (0..samples)
            .map(|i| hump(phase(i) - 0.75, 2500.0, 60.0))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_study_population_matches_the_thesis_summary() {
        // Thesis 4.1: mass 488.2 ± 73.2 kg, height 1.56 ± 0.19 m, age 9.8 ± 4.9 years.
        let n = THESIS_HORSES.len() as f64;
        let mean = |f: fn(&ThesisHorse) -> f64| THESIS_HORSES.iter().map(f).sum::<f64>() / n;
        let sd = |f: fn(&ThesisHorse) -> f64, m: f64| {
            (THESIS_HORSES
                .iter()
                .map(|h| (f(h) - m).powi(2))
                .sum::<f64>()
                / (n - 1.0))
                .sqrt()
        };
        let m = mean(|h| h.mass_kg);
        assert_relative_eq!(m, 488.2, epsilon = 0.1);
        assert_relative_eq!(sd(|h| h.mass_kg, m), 73.2, epsilon = 0.1);
        let h = mean(|h| h.height_m);
        assert_relative_eq!(h, 1.56, epsilon = 0.01);
        assert_relative_eq!(sd(|h| h.height_m, h), 0.19, epsilon = 0.01);
        assert_relative_eq!(mean(|h| h.age_years), 9.857, epsilon = 0.01);
    }

    #[test]
    fn breed_means_match_the_thesis_text() {
        // "two sound thoroughbreds … 126.5 N/m and 214.5 N/m"; "three quarter horses …
        // 74 N/m and 156.3 N/m" (fore and hind pattern springs).
        let (tb, from) = thesis_breed_coefficients(Some("thoroughbred"));
        assert_eq!(from, Some("Thoroughbred"));
        assert_relative_eq!(tb.ks1, 126.5, epsilon = 1e-9);
        assert_relative_eq!(tb.kh1, 214.5, epsilon = 1e-9);
        let (qh, _) = thesis_breed_coefficients(Some("Quarter Horse"));
        assert_relative_eq!(qh.ks1, 74.0, epsilon = 1e-9);
        assert_relative_eq!(qh.kh1, 156.0, epsilon = 1e-9);
        let (_, from) = thesis_breed_coefficients(Some("Haflinger"));
        assert_eq!(from, None);
    }

    #[test]
    fn breed_keys_are_normalised() {
        assert_eq!(breed_key("Quarter Horse"), "quarter_horse");
        assert_eq!(breed_key("  Paso-Fino "), "paso_fino");
        assert_eq!(breed_key("Thoroughbred"), "thoroughbred");
    }
}

/// Walk figures per breed used to make realistic synthetic trials: peak vertical GRF of
/// the fore and hind limbs (N/kg, thesis section 6: thoroughbreds 6.3 and 4.2, quarter
/// horses 6.5 and 4.2, the paso fino 7.1 and 4.3) and a typical stride time (s): the
/// thesis's Figure 18 orders stride times thoroughbred > quarter horse > paso fino at
/// 1.5 m/s; the values are chosen inside the 0.9–1.3 s of the literature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BreedGait {
    pub fore_peak_n_per_kg: f64,
    pub hind_peak_n_per_kg: f64,
    pub stride_time_s: f64,
}

/// The walk figures of a breed; breeds the thesis did not study get the middle of the
/// literature's ranges (fore 6.7, hind 4.45 N/kg, 1.1 s).
pub fn breed_gait(breed: &str) -> BreedGait {
    match breed_key(breed).as_str() {
        "thoroughbred" => BreedGait {
            fore_peak_n_per_kg: 6.3,
            hind_peak_n_per_kg: 4.2,
            stride_time_s: 1.22,
        },
        "quarter_horse" => BreedGait {
            fore_peak_n_per_kg: 6.5,
            hind_peak_n_per_kg: 4.2,
            stride_time_s: 1.1,
        },
        "paso_fino" => BreedGait {
            fore_peak_n_per_kg: 7.1,
            hind_peak_n_per_kg: 4.3,
            stride_time_s: 0.95,
        },
        _ => BreedGait {
            fore_peak_n_per_kg: 6.7,
            hind_peak_n_per_kg: 4.45,
            stride_time_s: 1.1,
        },
    }
}
