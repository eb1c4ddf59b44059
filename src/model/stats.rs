//! Statistics for comparing series: Pearson `r` with its two-sided p-value, RMSE, peak
//! counting on periodic series (MODEL.md §7, §9).
//!
//! OWNER: helper "back-fit".

/// Pearson correlation and its two-sided p-value (Student's t with n − 2 degrees of freedom).
pub fn pearson(_x: &[f64], _y: &[f64]) -> Option<(f64, f64)> {
    todo!("back-fit helper")
}

/// Number of local maxima of a periodic series whose prominence is at least
/// `min_prominence_frac` of the series' range (MODEL.md §9 uses 0.05).
pub fn count_peaks_periodic(_x: &[f64], _min_prominence_frac: f64) -> usize {
    todo!("back-fit helper")
}
