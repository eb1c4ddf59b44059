//! CSV for a spreadsheet: a trial's series (`/api/v1/trials/{id}/series?format=csv`), the
//! cell escaping every CSV download uses, and the download answer itself.

use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};

use crate::http::ApiError;
use crate::pipeline::Series;

/// A CSV download: `text/csv` with `Content-Disposition: attachment` under `file_name`.
pub fn csv_download(file_name: &str, body: String) -> Result<Response, ApiError> {
    let disposition = format!("attachment; filename=\"{file_name}\"");
    Ok((
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static("text/csv; charset=utf-8"),
            ),
            (
                header::CONTENT_DISPOSITION,
                HeaderValue::try_from(disposition).map_err(ApiError::internal)?,
            ),
        ],
        body,
    )
        .into_response())
}

/// A text cell for a spreadsheet: one that a spreadsheet would read as a formula
/// (`=`, `+`, `-`, `@`, tab, CR) gets a leading `'`; quoted when it holds a separator.
pub fn csv_text(s: &str) -> String {
    let s = if s.starts_with(['=', '+', '-', '@', '\t', '\r']) {
        format!("'{s}")
    } else {
        s.to_string()
    };
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

/// The series as CSV: one row per sample, one column per series (empty cells for a
/// series the trial does not have).
pub fn series_csv(s: &Series) -> String {
    let mut columns: Vec<(String, Option<&[f64]>)> = vec![
        ("phase_pct".into(), Some(&s.phase_pct)),
        ("fore_top_force_n".into(), s.fore_top_force_n.as_deref()),
        ("hip_force_n".into(), s.hip_force_n.as_deref()),
        ("fore_grf_y_n".into(), Some(&s.fore_grf_y_n)),
        ("fore_grf_z_n".into(), Some(&s.fore_grf_z_n)),
        ("hind_grf_y_n".into(), Some(&s.hind_grf_y_n)),
        ("hind_grf_z_n".into(), Some(&s.hind_grf_z_n)),
        ("back_force_model_n".into(), Some(&s.back_force_model_n)),
        ("back_force_offset_n".into(), Some(&s.back_force_offset_n)),
        (
            "back_force_peak_to_low_n".into(),
            Some(&s.back_force_peak_to_low_n),
        ),
        (
            "back_force_measured_n".into(),
            s.back_force_measured_n.as_deref(),
        ),
    ];
    for j in &s.joints {
        let chain = j.chain.as_str();
        let base = if j.name.starts_with(&format!("{chain}_")) {
            j.name.clone()
        } else {
            format!("{chain}_{}", j.name)
        };
        for (suffix, v) in [
            ("force_y_n", &j.force_y_n),
            ("force_z_n", &j.force_z_n),
            ("force_n", &j.force_n),
            ("moment_nm", &j.moment_nm),
        ] {
            columns.push((format!("{base}_{suffix}"), Some(v.as_slice())));
        }
    }
    let mut out = String::new();
    let header: Vec<String> = columns.iter().map(|(n, _)| csv_text(n)).collect();
    out.push_str(&header.join(","));
    out.push('\n');
    for i in 0..s.phase_pct.len() {
        for (k, (_, v)) in columns.iter().enumerate() {
            if k > 0 {
                out.push(',');
            }
            if let Some(x) = v.and_then(|v| v.get(i)).filter(|x| x.is_finite()) {
                out.push_str(&x.to_string());
            }
        }
        out.push('\n');
    }
    out
}
