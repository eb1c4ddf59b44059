//! Synthetic walk trials. (in progress, lead)
