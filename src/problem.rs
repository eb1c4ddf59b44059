//! The one shape of "your input is wrong" shared by ingest, the stateless requests and the
//! CLI (and, later, mapped to RFC 9457 problem+json by the HTTP layer).

use serde::{Deserialize, Serialize};

/// One problem with an upload. `column` and `line` locate it where they apply (`line` is
/// the 1-based line of the CSV file, the header being line 1); `field` names a metadata
/// field.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Problem {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<u64>,
    pub message: String,
}

/// Rejected input (an upload or a request): one or more problems, each saying what is wrong and how to fix it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", .problems.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("; "))]
pub struct InvalidInput {
    pub problems: Vec<Problem>,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(field) = &self.field {
            write!(f, "field `{field}`: ")?;
        }
        if let Some(column) = &self.column {
            write!(f, "column `{column}`")?;
            if let Some(line) = self.line {
                write!(f, ", line {line}")?;
            }
            write!(f, ": ")?;
        } else if let Some(line) = self.line {
            write!(f, "line {line}: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl InvalidInput {
    /// One problem with a named request field.
    pub fn field(field: impl Into<String>, message: impl Into<String>) -> Self {
        InvalidInput {
            problems: vec![Problem {
                field: Some(field.into()),
                column: None,
                line: None,
                message: message.into(),
            }],
        }
    }

    /// One problem with a column, optionally at a CSV line.
    pub fn column(
        column: impl Into<String>,
        line: Option<u64>,
        message: impl Into<String>,
    ) -> Self {
        InvalidInput {
            problems: vec![Problem {
                field: None,
                column: Some(column.into()),
                line,
                message: message.into(),
            }],
        }
    }
}
