//! Typed errors of the readers, writers and the offline evaluation.

use std::path::PathBuf;

/// An error reading or writing a log, a trajectory or a relations file.
#[derive(Debug, thiserror::Error)]
pub enum OdomError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A line of a Carmen log or a relations file could not be parsed.
    #[error("{path}: line {line}: {reason}")]
    Parse {
        /// The file (`<clf>` or `<relations>` for text parsed from memory).
        path: PathBuf,
        /// 1-based line number in the (decompressed) file.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The log holds no laser scan.
    #[error("{path}: the log holds no laser scan")]
    NoScans {
        /// The log.
        path: PathBuf,
    },
}

impl OdomError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        OdomError::Io {
            path: path.into(),
            source,
        }
    }

    /// The same error naming the file `path` (the parsers, reading text from memory or a
    /// stream, name a placeholder).
    pub(crate) fn in_file(self, path: &std::path::Path) -> Self {
        match self {
            OdomError::Io { source, .. } => OdomError::io(path, source),
            OdomError::Parse { line, reason, .. } => OdomError::Parse {
                path: path.to_path_buf(),
                line,
                reason,
            },
            other => other,
        }
    }
}
