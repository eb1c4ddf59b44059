//! The demo set loaded into an empty database: the thesis's seven horses with synthetic
//! trials, clearly marked as demo data.
//! OWNER: helper "plots-demo". Contract below; keep the signatures.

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

/// The demo set; deterministic.
pub fn demo_set() -> Vec<DemoHorse> {
    todo!("plots-demo helper")
}
