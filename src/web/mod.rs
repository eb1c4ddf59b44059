//! Server-rendered output for people: SVG plots now; the staff web pages later (issue 5).

pub mod plot;
