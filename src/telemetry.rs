//! Prometheus metrics in the text exposition format (`GET /metrics`): HTTP requests and
//! their latency by method, route and status; the job queue's depth and jobs by status
//! (read from the database at scrape time); job outcomes since start; live workers.
//!
//! Hand-rolled rather than a metrics crate: a handful of series, one mutex, no global
//! registry (each [`crate::app::App`] has its own, so tests do not share counters).
//!
//! Also the text log's field formatting ([`EscapedFields`]): every value a client can put
//! in a log line (a trial's metadata in a job's failure reason, a path, an error's text) is
//! written so that it cannot start a line or a field of its own.

use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt::Write;
use std::sync::atomic::Ordering;
use std::sync::Mutex;

use crate::db::StatusCounts;
use crate::jobs::Queue;

/// Upper bounds of the latency histogram's buckets, seconds.
pub const LATENCY_BUCKETS_S: [f64; 14] = [
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 10.0, 30.0,
];

#[derive(Debug, Default, Clone)]
struct Series {
    count: u64,
    sum_s: f64,
    /// Non-cumulative counts per bucket; the last is `+Inf`.
    buckets: [u64; LATENCY_BUCKETS_S.len() + 1],
}

/// Request counters and latency histograms.
#[derive(Debug, Default)]
pub struct HttpMetrics {
    series: Mutex<HashMap<(String, String, u16), Series>>,
    /// What the authentication layer did with the callers' credentials.
    pub auth: AuthCounters,
}

/// Counters of the authentication layer (`/metrics`).
#[derive(Debug, Default)]
pub struct AuthCounters {
    /// Bearer tokens and sign-ins that signed no one in.
    pub failures: std::sync::atomic::AtomicU64,
    /// Attempts answered 429 by the brake on failed sign-ins, before any lookup.
    pub braked: std::sync::atomic::AtomicU64,
    /// Bearer tokens found verified in memory, and those looked up in the database.
    pub cache_hits: std::sync::atomic::AtomicU64,
    pub cache_misses: std::sync::atomic::AtomicU64,
}

impl AuthCounters {
    fn render(&self, out: &mut String) {
        let counters = [
            ("horseback_auth_failures_total", "Bearer tokens and sign-ins that signed no one in.", &self.failures),
            ("horseback_auth_braked_total", "Sign-in attempts refused with 429 by the brake on failed sign-ins (per client address).", &self.braked),
            ("horseback_token_cache_hits_total", "Bearer tokens answered from the verified tokens in memory.", &self.cache_hits),
            ("horseback_token_cache_misses_total", "Bearer tokens looked up in the database.", &self.cache_misses),
        ];
        for (name, help, n) in counters {
            let _ = writeln!(out, "# HELP {name} {help}");
            let _ = writeln!(out, "# TYPE {name} counter");
            let _ = writeln!(out, "{name} {}", n.load(Ordering::Relaxed));
        }
    }
}

impl HttpMetrics {
    /// Count one answered request. `route` is the matched route pattern (bounded
    /// cardinality), never the raw path.
    pub fn record(&self, method: &str, route: &str, status: u16, seconds: f64) {
        let bucket = LATENCY_BUCKETS_S
            .iter()
            .position(|b| seconds <= *b)
            .unwrap_or(LATENCY_BUCKETS_S.len());
        let mut map = self.series.lock().unwrap_or_else(|p| p.into_inner());
        let s = map
            .entry((method.to_string(), route.to_string(), status))
            .or_default();
        s.count += 1;
        s.sum_s += seconds;
        s.buckets[bucket] += 1;
    }

    /// The request count of one series (tests).
    pub fn count(&self, method: &str, route: &str, status: u16) -> u64 {
        let map = self.series.lock().unwrap_or_else(|p| p.into_inner());
        map.get(&(method.to_string(), route.to_string(), status))
            .map_or(0, |s| s.count)
    }

    fn render(&self, out: &mut String) {
        let map = self.series.lock().unwrap_or_else(|p| p.into_inner());
        let mut keys: Vec<_> = map.keys().cloned().collect();
        keys.sort();
        out.push_str("# HELP horseback_http_requests_total HTTP requests answered, by method, route and status.\n");
        out.push_str("# TYPE horseback_http_requests_total counter\n");
        for k in &keys {
            let s = &map[k];
            let _ = writeln!(
                out,
                "horseback_http_requests_total{{{}}} {}",
                labels(k),
                s.count
            );
        }
        out.push_str("# HELP horseback_http_request_duration_seconds Time to answer HTTP requests, by method, route and status.\n");
        out.push_str("# TYPE horseback_http_request_duration_seconds histogram\n");
        for k in &keys {
            let s = &map[k];
            let l = labels(k);
            let mut cumulative = 0;
            for (i, b) in LATENCY_BUCKETS_S.iter().enumerate() {
                cumulative += s.buckets[i];
                let _ = writeln!(
                    out,
                    "horseback_http_request_duration_seconds_bucket{{{l},le=\"{b}\"}} {cumulative}"
                );
            }
            cumulative += s.buckets[LATENCY_BUCKETS_S.len()];
            let _ = writeln!(
                out,
                "horseback_http_request_duration_seconds_bucket{{{l},le=\"+Inf\"}} {cumulative}"
            );
            let _ = writeln!(
                out,
                "horseback_http_request_duration_seconds_sum{{{l}}} {}",
                s.sum_s
            );
            let _ = writeln!(
                out,
                "horseback_http_request_duration_seconds_count{{{l}}} {}",
                s.count
            );
        }
    }
}

fn escape(v: &str) -> String {
    v.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

fn labels((method, route, status): &(String, String, u16)) -> String {
    format!(
        "method=\"{}\",route=\"{}\",status=\"{status}\"",
        escape(method),
        escape(route)
    )
}

/// One gauge per job status.
fn by_status(out: &mut String, name: &str, help: &str, c: StatusCounts) {
    let _ = writeln!(out, "# HELP {name} {help}");
    let _ = writeln!(out, "# TYPE {name} gauge");
    for (status, n) in [
        ("queued", c.queued),
        ("running", c.running),
        ("done", c.done),
        ("failed", c.failed),
    ] {
        let _ = writeln!(out, "{name}{{status=\"{status}\"}} {n}");
    }
}

/// The whole exposition: HTTP series, then the queue (`jobs`, the trial jobs, and
/// `recompute`, the prediction jobs, from the database).
pub fn render(
    http: &HttpMetrics,
    queue: &Queue,
    jobs: StatusCounts,
    recompute: StatusCounts,
) -> String {
    let mut out = String::new();
    http.render(&mut out);
    http.auth.render(&mut out);
    out.push_str("# HELP horseback_jobs_queue_depth Jobs waiting to run.\n");
    out.push_str("# TYPE horseback_jobs_queue_depth gauge\n");
    let _ = writeln!(out, "horseback_jobs_queue_depth {}", jobs.queued);
    by_status(
        &mut out,
        "horseback_jobs",
        "Jobs in the database, by status.",
        jobs,
    );
    by_status(
        &mut out,
        "horseback_recompute_jobs",
        "Prediction recompute jobs in the database, by status.",
        recompute,
    );
    let o = &queue.outcomes;
    out.push_str("# HELP horseback_job_outcomes_total Jobs finished by this process since it started, by outcome.\n");
    out.push_str("# TYPE horseback_job_outcomes_total counter\n");
    for (outcome, n) in [
        ("done", o.done.load(Ordering::Relaxed)),
        ("failed", o.failed.load(Ordering::Relaxed)),
        ("retried", o.retried.load(Ordering::Relaxed)),
        ("lost", o.lost.load(Ordering::Relaxed)),
    ] {
        let _ = writeln!(
            out,
            "horseback_job_outcomes_total{{outcome=\"{outcome}\"}} {n}"
        );
    }
    out.push_str(
        "# HELP horseback_job_compute_seconds_total Time the workers spent running the model (and encoding its results).\n",
    );
    out.push_str("# TYPE horseback_job_compute_seconds_total counter\n");
    let _ = writeln!(
        out,
        "horseback_job_compute_seconds_total {}",
        o.compute_us.load(Ordering::Relaxed) as f64 / 1e6
    );
    let (alive, started) = queue.workers();
    out.push_str("# HELP horseback_workers Workers of the job pool: started, and still running.\n");
    out.push_str("# TYPE horseback_workers gauge\n");
    let _ = writeln!(out, "horseback_workers{{state=\"started\"}} {started}");
    let _ = writeln!(out, "horseback_workers{{state=\"alive\"}} {alive}");
    out
}

/// A log value as the text log writes it: control characters escaped (`\n`, `\r`, `\t`,
/// `\x1b`, …), so that nothing a client sent can end the line or colour a terminal; and,
/// when `quoted` (a field's value, not the message), in double quotes with `"` and `\`
/// escaped whenever it holds a space, `=`, a quote, a backslash or a control character, so
/// that `abc" principal=admin` stays one field's value.
pub fn escape_log_value(text: &str, quoted: bool) -> Cow<'_, str> {
    let special = |c: char| breaks(c) || (quoted && matches!(c, ' ' | '"' | '=' | '\\'));
    if !(text.chars().any(special) || quoted && text.is_empty()) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    if quoted {
        out.push('"');
    }
    for c in text.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '"' | '\\' if quoted => {
                out.push('\\');
                out.push(c);
            }
            c if c.is_control() && (c as u32) < 0x100 => {
                let _ = write!(out, "\\x{:02x}", c as u32);
            }
            c if breaks(c) => {
                let _ = write!(out, "\\u{{{:x}}}", c as u32);
            }
            c => out.push(c),
        }
    }
    if quoted {
        out.push('"');
    }
    Cow::Owned(out)
}

/// A control character, or one of Unicode's line and paragraph separators.
fn breaks(c: char) -> bool {
    c.is_control() || matches!(c, '\u{2028}' | '\u{2029}')
}

/// The text log's fields, each written by [`escape_log_value`] (`message` unquoted, the
/// others `name=value`). The JSON log needs none of this: JSON escapes its strings.
#[derive(Debug, Default, Clone, Copy)]
pub struct EscapedFields;

impl<'w> tracing_subscriber::fmt::FormatFields<'w> for EscapedFields {
    fn format_fields<R: tracing_subscriber::field::RecordFields>(
        &self,
        writer: tracing_subscriber::fmt::format::Writer<'w>,
        fields: R,
    ) -> std::fmt::Result {
        let mut visitor = EscapingVisitor {
            writer,
            first: true,
            result: Ok(()),
        };
        fields.record(&mut visitor);
        visitor.result
    }
}

struct EscapingVisitor<'w> {
    writer: tracing_subscriber::fmt::format::Writer<'w>,
    first: bool,
    result: std::fmt::Result,
}

impl EscapingVisitor<'_> {
    fn write(&mut self, field: &tracing::field::Field, text: &str) {
        let name = field.name();
        if self.result.is_err() || name.starts_with("log.") {
            return;
        }
        let sep = if std::mem::take(&mut self.first) {
            ""
        } else {
            " "
        };
        self.result = if name == "message" {
            write!(self.writer, "{sep}{}", escape_log_value(text, false))
        } else {
            let name = name.strip_prefix("r#").unwrap_or(name);
            write!(self.writer, "{sep}{name}={}", escape_log_value(text, true))
        };
    }
}

impl tracing::field::Visit for EscapingVisitor<'_> {
    fn record_str(&mut self, field: &tracing::field::Field, value: &str) {
        self.write(field, value);
    }

    fn record_debug(&mut self, field: &tracing::field::Field, value: &dyn std::fmt::Debug) {
        self.write(field, &format!("{value:?}"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_value_cannot_start_a_line_or_a_field() {
        assert_eq!(escape_log_value("walk", true), "walk");
        assert_eq!(
            escape_log_value("no escapes: a=b", false),
            "no escapes: a=b"
        );
        assert_eq!(
            escape_log_value("walk\n2026-12-22T00:00:00Z ERROR forged", false),
            "walk\\n2026-12-22T00:00:00Z ERROR forged"
        );
        assert_eq!(
            escape_log_value("\u{1b}[31mred\r", false),
            "\\x1b[31mred\\r"
        );
        assert_eq!(
            escape_log_value("abc\" principal=admin", true),
            "\"abc\\\" principal=admin\""
        );
        assert_eq!(escape_log_value("a\\b", true), "\"a\\\\b\"");
        assert_eq!(escape_log_value("", true), "\"\"");
        assert_eq!(escape_log_value("\u{85}\u{2028}", false), "\\x85\\u{2028}");
    }

    #[test]
    fn histogram_buckets_are_cumulative_and_end_at_the_count() {
        let m = HttpMetrics::default();
        m.record("GET", "/a", 200, 0.0001);
        m.record("GET", "/a", 200, 0.003);
        m.record("GET", "/a", 200, 100.0);
        let mut out = String::new();
        m.render(&mut out);
        assert!(out.contains(
            "horseback_http_requests_total{method=\"GET\",route=\"/a\",status=\"200\"} 3"
        ));
        assert!(out.contains("route=\"/a\",status=\"200\",le=\"0.0005\"} 1\n"));
        assert!(out.contains("route=\"/a\",status=\"200\",le=\"0.005\"} 2\n"));
        assert!(out.contains("route=\"/a\",status=\"200\",le=\"30\"} 2\n"));
        assert!(out.contains("route=\"/a\",status=\"200\",le=\"+Inf\"} 3\n"));
    }
}
