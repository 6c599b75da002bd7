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
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// Parses RON, mapping errors to file:line:column.
pub fn parse_ron<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, GraspError> {
    ron_options().from_str(text).map_err(|e| GraspError::Syntax {
        origin: origin.to_string(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    })
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then rename.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<(), GraspError> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(d) = dir {
        std::fs::create_dir_all(d).map_err(|e| GraspError::io(d, e))?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| GraspError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        GraspError::io(path, e)
    })
}
