//! Scenario errors: every message names the file (or built-in), the field path and the value.
use thiserror::Error;

/// What is wrong with a scenario.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ScenarioError {
    /// Neither a built-in name nor a readable file.
    #[error(
        "scenario `{0}`: not a built-in (see `etcoop scenarios`) and not a readable file: {1}"
    )]
    NotFound(String, String),
    /// TOML syntax error.
    #[error("{origin}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Parse {
        /// File or built-in name.
        origin: String,
        /// Parser message.
        message: String,
        /// Line, if known.
        line: Option<usize>,
    },
    /// A field has a wrong type, an unknown name, or a value out of range.
    #[error("{origin}: field `{field}`: {message}")]
    Field {
        /// File or built-in name.
        origin: String,
        /// Dotted path of the field.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// A `--set key=value` could not be applied.
    #[error("--set {set}: {message}")]
    Override {
        /// The override as given.
        set: String,
        /// Why it failed.
        message: String,
    },
}

impl From<crate::decode::FieldError> for ScenarioError {
    /// A section check's `(field path, message)`; the origin is filled in by `load`.
    fn from((field, message): crate::decode::FieldError) -> Self {
        ScenarioError::Field {
            origin: String::new(),
            field,
            message,
        }
    }
}
