//! How far a prediction can be trusted ([`Confidence`]), from its source and the horse's
//! own trials it rests on, and where it comes from in a therapist's words.

use crate::model::prediction::PredictionSource;

wire_enum! {
    /// How far a prediction can be trusted, from where it came from and how many of the
    /// horse's own trials it rests on.
    #[serde(rename_all = "snake_case")]
    pub enum Confidence {
        /// Fitted to the horse's own back-force measurement, on two or more trials.
        High,
        /// Fitted on one trial only, or its breed's model on two or more of its own trials.
        Moderate,
        /// Its breed's model on one trial of its own, or a breed template (no trial of its own).
        Low,
    }
}

impl Confidence {
    /// The confidence of a prediction from `source` on `own_trials` trials of the horse,
    /// and why, in words.
    pub fn of(source: PredictionSource, own_trials: usize) -> (Confidence, String) {
        let trials = |n: usize| {
            if n == 1 {
                "one trial".to_string()
            } else {
                format!("{n} trials")
            }
        };
        match source {
            PredictionSource::Fitted if own_trials >= 2 => (
                Confidence::High,
                format!("measured on this horse and fitted to {}", trials(own_trials)),
            ),
            PredictionSource::Fitted => (
                Confidence::Moderate,
                "measured on this horse, but from one trial only: a second trial would confirm it".into(),
            ),
            // A direct measurement of the force under a load on the saddle, but with a
            // phone rather than a lab's sensors: below a lab fit, above any estimate.
            PredictionSource::MeasuredImu => (
                Confidence::Moderate,
                if own_trials >= 2 {
                    format!("measured with a phone on the saddle, on {} recordings, without a gait lab", own_trials)
                } else {
                    "measured with a phone on the saddle, on one recording: a second recording on another day would confirm it".into()
                },
            ),
            PredictionSource::BreedMass if own_trials >= 2 => (
                Confidence::Moderate,
                format!("estimated from its breed and body mass on {} of its own, without a back-force measurement", trials(own_trials)),
            ),
            PredictionSource::BreedMass => (
                Confidence::Low,
                "estimated from its breed and body mass on one trial of its own, without a back-force measurement".into(),
            ),
            PredictionSource::BreedTemplate => (
                Confidence::Low,
                "estimated from other horses of its breed, scaled to its mass: no trial of this horse yet".into(),
            ),
        }
    }
}

/// Where a prediction comes from, in a therapist's words.
pub fn source_words(s: PredictionSource) -> &'static str {
    match s {
        PredictionSource::Fitted => "measured on this horse",
        PredictionSource::MeasuredImu => "measured with a phone on this horse's saddle",
        PredictionSource::BreedMass => "estimated from its breed and body mass",
        PredictionSource::BreedTemplate => "estimated from other horses of its breed",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confidence_follows_the_table_of_the_docs() {
        // docs/model.md#matching, "Confidence".
        use PredictionSource::*;
        for (source, trials, want) in [
            (Fitted, 2, Confidence::High),
            (Fitted, 1, Confidence::Moderate),
            (MeasuredImu, 2, Confidence::Moderate),
            (MeasuredImu, 1, Confidence::Moderate),
            (BreedMass, 3, Confidence::Moderate),
            (BreedMass, 1, Confidence::Low),
            (BreedTemplate, 0, Confidence::Low),
        ] {
            let (got, why) = Confidence::of(source, trials);
            assert_eq!(got, want, "{source:?} on {trials}");
            assert!(!why.is_empty());
        }
        assert_eq!(
            Confidence::of(Fitted, 2).1,
            "measured on this horse and fitted to 2 trials"
        );
    }
}
