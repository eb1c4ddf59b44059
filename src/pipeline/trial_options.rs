//! The options stored with a trial that are not its metadata: how to read it (the marker
//! map) and how to model it (the back-model inputs and the back model). An upload's
//! options are parsed once (`http::upload`), stored as JSON with the trial, and read back by
//! the worker that processes it, so both stages run the trial the same way.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{ModelKind, ProcessOptions};
use crate::ingest::IngestOptions;
use crate::model::back::BackModel;

/// Options stored with a trial that are not its metadata: how to read and model it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct TrialOptions {
    /// Upload marker name → model landmark name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub marker_map: BTreeMap<String, String>,
    /// Back-model inputs; `None`: full when the trial has markers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelKind>,
    /// The back model (docs/model.md#weight-anchor); `None`: the default, anchored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub back_model: Option<BackModel>,
}

impl TrialOptions {
    pub fn ingest(&self) -> IngestOptions {
        IngestOptions {
            marker_map: self.marker_map.clone(),
        }
    }

    /// The processing options for a horse of `mass_kg` and `breed`.
    pub fn process(&self, mass_kg: f64, breed: &str) -> ProcessOptions {
        let mut opts = ProcessOptions::new(mass_kg);
        opts.breed = Some(breed.to_string());
        opts.model = self.model;
        opts.back_model = self.back_model.unwrap_or_default();
        opts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_options_round_trip_and_default_to_nothing() {
        let o: TrialOptions = serde_json::from_value(serde_json::json!({})).expect("empty");
        assert_eq!(o, TrialOptions::default());
        let o = TrialOptions {
            marker_map: [("LF_hoof".to_string(), "fore_coffin".to_string())].into(),
            model: Some(ModelKind::Approximate),
            back_model: Some(BackModel::Thesis),
        };
        let back: TrialOptions =
            serde_json::from_value(serde_json::to_value(&o).expect("ser")).expect("de");
        assert_eq!(back, o);
        assert_eq!(
            o.process(500.0, "Arabian").model,
            Some(ModelKind::Approximate)
        );
        assert_eq!(o.process(500.0, "Arabian").back_model, BackModel::Thesis);
        assert_eq!(
            TrialOptions::default().process(500.0, "Arabian").back_model,
            BackModel::Anchored
        );
        assert_eq!(
            serde_json::to_value(&o).expect("ser")["back_model"],
            serde_json::json!("thesis")
        );
    }
}
