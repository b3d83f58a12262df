//! The library's error type. `Input` errors are the user's to fix (exit code 2); the rest are
//! failures of the machine or of the program (exit code 1).

use std::path::PathBuf;

/// An error of pidsph.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: an unknown or invalid parameter, case or file. The message names it and says
    /// what would be valid.
    #[error("{0}")]
    Input(String),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Writing a CSV table failed.
    #[error("{path}: {source}")]
    Csv {
        path: PathBuf,
        #[source]
        source: csv::Error,
    },
}

impl Error {
    /// Whether the error is the user's input (exit code 2).
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input(_))
    }

    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    pub fn csv(path: impl Into<PathBuf>, source: csv::Error) -> Self {
        Error::Csv {
            path: path.into(),
            source,
        }
    }
}

/// Shorthand for an input error built with `format!`.
#[macro_export]
macro_rules! input_error {
    ($($arg:tt)*) => { $crate::error::Error::Input(format!($($arg)*)) };
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
