//! Typed errors for everything read from a file or a user: syntax errors carry
//! file:line:column, invalid values carry the field path and the rule broken.

use serde::de::DeserializeOwned;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum GraspError {
    /// Malformed RON.
    #[error("{origin}:{line}:{column}: {message}")]
    Syntax {
        origin: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A value that parses but breaks a rule.
    #[error("{origin}: {field}: {rule}")]
    Invalid {
        origin: String,
        field: String,
        rule: String,
    },
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Output(String),
}

impl GraspError {
    pub fn invalid(origin: &str, field: impl Into<String>, rule: impl Into<String>) -> Self {
        GraspError::Invalid {
            origin: origin.to_string(),
            field: field.into(),
            rule: rule.into(),
        }
    }

    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        GraspError::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

/// RON options used for every human-written file: `Some(..)` may be omitted.
pub(crate) fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// Parses RON, mapping errors to file:line:column.
pub(crate) fn parse_ron<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, GraspError> {
    ron_options().from_str(text).map_err(|e| GraspError::Syntax {
        origin: origin.to_string(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    })
}
