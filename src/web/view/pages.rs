//! The pages' view structs: what each template shows, as text the page can print, built
//! by the handlers in [`crate::web`].

use askama::Template;

use super::{Chrome, Field};
use crate::domain::Status;

#[derive(Template)]
#[template(path = "error.html")]
pub struct ErrorPage {
    pub chrome: Chrome,
    pub title: String,
    pub message: String,
}

/// One row of the horses list.
#[derive(Debug, Clone)]
pub struct HorseRow {
    pub id: String,
    pub name: String,
    pub breed: String,
    pub mass: String,
    pub height: String,
    pub source: String,
    pub peak: String,
    pub dlf: String,
    pub symmetry: String,
    pub soundness: String,
    pub trials: String,
    pub demo: bool,
    /// Its intensity word ("gentle", …, fixed thresholds); "–" without a prediction.
    pub intensity: String,
    /// Its place among the herd in words; empty without.
    pub position: String,
}

#[derive(Template)]
#[template(path = "horses.html")]
pub struct HorsesPage {
    pub chrome: Chrome,
    pub filters: Vec<Field>,
    pub rows: Vec<HorseRow>,
    /// Horses stored, filtered or not.
    pub total: usize,
    /// A filter is set (the rows are those of this page that match).
    pub filtered: bool,
    /// This is not the first page.
    pub later_page: bool,
    /// The next page's URL; empty on the last page.
    pub next: String,
    /// The first page's URL, with the filters.
    pub first_page: String,
    /// The spreadsheet of the listed horses (`/api/v1/horses.csv` with breed and text filters).
    pub csv: String,
    /// How many horses have a prediction (and so a movement word).
    pub herd: usize,
    /// What the movement words mean.
    pub intensity_note: String,
}

#[derive(Template)]
#[template(path = "horse_form.html")]
pub struct HorseFormPage {
    pub chrome: Chrome,
    pub heading: String,
    pub action: String,
    pub cancel: String,
    pub fields: Vec<Field>,
    pub problems: Vec<String>,
}

/// A horse's trial in its list.
#[derive(Debug, Clone)]
pub struct TrialRow {
    pub id: String,
    pub name: String,
    pub created: String,
    pub side: String,
    pub status: Status,
    pub status_words: String,
    pub active: bool,
    pub job_id: String,
    pub error: String,
    pub peak: String,
    pub dlf: String,
    pub fit_r: String,
}

/// A key–value line.
#[derive(Debug, Clone)]
pub struct Item {
    pub key: String,
    pub value: String,
    /// The glossary anchor that explains the key (`/help#dlf`); empty for none.
    pub help: &'static str,
}

pub fn item(key: &str, value: impl Into<String>) -> Item {
    Item {
        key: key.to_string(),
        value: value.into(),
        help: "",
    }
}

impl Item {
    /// Link the key to its glossary entry, one of [`crate::web::help::ANCHORS`].
    pub fn help(mut self, anchor: &'static str) -> Item {
        debug_assert!(
            crate::web::help::ANCHORS.contains(&anchor),
            "no #{anchor} on /help"
        );
        self.help = anchor;
        self
    }
}

#[derive(Template)]
#[template(path = "horse.html")]
pub struct HorsePage {
    pub chrome: Chrome,
    pub id: String,
    pub name: String,
    pub details: Vec<Item>,
    pub notes: String,
    pub trials: Vec<TrialRow>,
    pub any_active: bool,
    /// The prediction's metrics; empty when there is no prediction.
    pub prediction: Vec<Item>,
    pub no_prediction: String,
    pub plot_alt: String,
    pub uncertainty_note: String,
    pub assumptions: Vec<String>,
    pub symmetry: Vec<Item>,
    pub symmetry_note: String,
    pub breed_model: Vec<Item>,
    pub breed_model_key: String,
    /// How riders got on with it; `None` for a viewer (rider data: [`crate::web::horse::Feedback`]).
    pub feedback: Option<crate::web::horse::Feedback>,
}

#[derive(Template)]
#[template(path = "upload.html")]
pub struct UploadPage {
    pub chrome: Chrome,
    pub horse_id: String,
    pub horse_name: String,
    pub file_error: Option<String>,
    pub fields: Vec<Field>,
    pub options: Vec<Field>,
    /// Open the model options when one is set or wrong.
    pub options_open: bool,
    pub problems: Vec<String>,
    /// The phone-recording form (`/horses/{id}/upload-phone`), not the lab trial's.
    pub phone: bool,
    /// The lab trial's columns, required ones first ([`crate::ingest::column_docs`]).
    pub columns: Vec<ColumnRow>,
}

/// One group of a lab trial's columns on the upload page.
pub struct ColumnRow {
    pub names: Vec<String>,
    pub what: String,
    pub unit: String,
    /// When it is needed, in words ("Required", "Optional", …).
    pub need: &'static str,
}

#[derive(Template)]
#[template(path = "job.html")]
pub struct JobPage {
    pub chrome: Chrome,
    pub id: String,
    pub status: Status,
    pub status_words: String,
    pub progress: f64,
    pub progress_pct: String,
    pub finished: bool,
    pub attempts: String,
    pub error: String,
    pub trial_id: String,
    pub horse_id: String,
    pub horse_name: String,
    /// The result in brief once done.
    pub result: Vec<Item>,
    pub warnings: Vec<String>,
}

#[derive(Template)]
#[template(path = "trial.html")]
pub struct TrialPage {
    pub chrome: Chrome,
    pub id: String,
    pub title: String,
    pub horse_id: String,
    pub horse_name: String,
    pub status: Status,
    pub status_words: String,
    pub active: bool,
    pub job_id: String,
    pub error: String,
    pub duplicate: bool,
    pub details: Vec<Item>,
    pub done: bool,
    pub metrics: Vec<Item>,
    pub fit: Vec<Item>,
    pub fit_coefficients: Vec<Item>,
    pub fit_note: String,
    pub warnings: Vec<String>,
    /// A phone recording (docs/model.md#field-measurement): `metrics` are its figures.
    pub phone: bool,
    /// A phone recording's timeline in words, a line a stretch ("0–8 s: the phone handled").
    pub timeline: Vec<String>,
    /// Which walks made its profile, in a sentence.
    pub walks_used: String,
    /// Left out of predictions by a person.
    pub excluded: bool,
    /// The caller may leave it out or take it back (an editor), or delete it (an admin).
    pub can_edit: bool,
    pub can_delete: bool,
}

/// `templates/trial_delete.html`: "Delete this trial?", with the button that does it.
#[derive(Template)]
#[template(path = "trial_delete.html")]
pub struct TrialDeletePage {
    pub chrome: Chrome,
    pub id: String,
    pub title: String,
    pub horse_id: String,
    pub horse_name: String,
}

/// A check of one ranked horse.
#[derive(Debug, Clone)]
pub struct CheckRow {
    pub criterion: String,
    pub value: String,
    pub target: String,
    pub verdict: String,
    pub share: String,
    pub note: String,
}

/// One ranked horse.
#[derive(Debug, Clone)]
pub struct MatchRow {
    pub rank: usize,
    pub id: String,
    pub name: String,
    pub breed: String,
    /// A demo horse (made-up data).
    pub demo: bool,
    /// The score as a whole percentage, rounded down.
    pub score: String,
    /// The verdict in one sentence ("Misses …" whenever a target is missed).
    pub headline: String,
    pub meets_all: bool,
    pub source: String,
    pub confidence: String,
    pub confidence_note: String,
    /// Its movement word and place among the herd; empty without.
    pub bands: String,
    /// Its back-force plot for this rider, on the axis shared by the list.
    pub plot: String,
    pub predicted: Vec<Item>,
    pub checks: Vec<CheckRow>,
}

/// The ranked horses of one verdict (fits, fits partly, does not fit).
#[derive(Debug, Clone)]
pub struct MatchGroup {
    /// "Fits (3)".
    pub title: String,
    /// What the verdict means.
    pub hint: String,
    pub items: Vec<MatchRow>,
}

/// One excluded horse.
#[derive(Debug, Clone)]
pub struct ExcludedRow {
    pub id: String,
    pub name: String,
    pub demo: bool,
    pub reasons: Vec<String>,
}

#[derive(Template)]
#[template(path = "match.html")]
pub struct MatchPage {
    pub chrome: Chrome,
    pub rider: Vec<Field>,
    pub needs: Vec<Field>,
    pub constraints: Vec<Field>,
    pub sources: Vec<Field>,
    pub problems: Vec<String>,
    pub ran: bool,
    /// The ranked horses by verdict, best first (ranks run on across the groups).
    pub groups: Vec<MatchGroup>,
    pub ranked_total: usize,
    /// The first excluded horses listed (the API's `excluded_limit`).
    pub excluded: Vec<ExcludedRow>,
    pub excluded_total: usize,
    /// "Soundness: 3 horses", one per rule.
    pub excluded_counts: Vec<String>,
    /// When no horse passes: the nearest, with the rules each breaks.
    pub nearest: Vec<ExcludedRow>,
    /// What the movement words mean.
    pub bands: String,
    /// How the intensity preset was applied, in words; empty without one.
    pub intensity: String,
    pub assumption: String,
    /// `/compare` of the best (up to four) ranked horses for this rider; empty below two.
    pub compare: String,
}

/// A horse named on the breeds page.
#[derive(Debug, Clone)]
pub struct HorseLink {
    pub id: String,
    pub name: String,
    pub fitted: bool,
}

/// A horse's prediction plot on a page that compares horses (one axis for all).
#[derive(Debug, Clone)]
pub struct HorsePlot {
    pub id: String,
    pub name: String,
    /// The plot's URL, with the page's common `y_max`.
    pub src: String,
    pub alt: String,
}

/// One breed model.
#[derive(Debug, Clone)]
pub struct BreedRow {
    pub key: String,
    pub breed: String,
    pub horses: usize,
    pub fitted_horses: usize,
    pub source: String,
    pub springs: Vec<Item>,
    pub dampers: Vec<Item>,
    pub members: Vec<HorseLink>,
    pub from_other: Vec<String>,
    /// The first few members' predicted plots, on the page's common axis.
    pub plots: Vec<HorsePlot>,
    /// Members with a prediction beyond those plotted.
    pub more_plots: usize,
}

#[derive(Template)]
#[template(path = "breeds.html")]
pub struct BreedsPage {
    pub chrome: Chrome,
    pub breeds: Vec<BreedRow>,
    /// What the plots' common axis is, in words; empty without plots.
    pub axis_note: String,
}
