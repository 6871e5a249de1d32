//! Errors of the core crate.

use thiserror::Error;

/// A task file or catalog name that cannot be used. Messages name the file, the field and
/// what to change.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TaskError {
    /// The file could not be read.
    #[error("{file}: cannot read task file: {message}")]
    Io {
        /// File path.
        file: String,
        /// OS error.
        message: String,
    },
    /// The TOML is malformed or a field has the wrong type or an unknown name.
    #[error("{file}: {message}")]
    Parse {
        /// File path.
        file: String,
        /// Parser message (with line and column).
        message: String,
    },
    /// The file parses but describes an impossible task.
    #[error("{}{field}: {message}", file.as_ref().map(|f| format!("{f}: ")).unwrap_or_default())]
    Invalid {
        /// File path, once known.
        file: Option<String>,
        /// Field path, e.g. `objects[3].pose`.
        field: String,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A sized catalog family (`nrs/open-space-N`, …) asked for a size it does not have.
    #[error("`{name}`: the catalog family `{family}-N` takes N (the number of objects) from {min} to {max}; ask for e.g. `{family}-{max}`")]
    CatalogSize {
        /// What was asked for.
        name: String,
        /// The family, e.g. `nrs/open-space`.
        family: String,
        /// Smallest N.
        min: u32,
        /// Largest N.
        max: u32,
    },
    /// Neither a file nor a catalog name.
    #[error("`{name}` is neither a task file nor a catalog name; catalog names are: {}", known.join(", "))]
    NotFound {
        /// What was asked for.
        name: String,
        /// Catalog names.
        known: Vec<String>,
    },
}

impl TaskError {
    /// Attaches the file name to a validation error.
    pub fn in_file(self, file: &str) -> TaskError {
        match self {
            TaskError::Invalid {
                file: None,
                field,
                message,
            } => TaskError::Invalid {
                file: Some(file.to_string()),
                field,
                message,
            },
            e => e,
        }
    }
}
