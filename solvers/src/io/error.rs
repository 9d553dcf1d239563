//! Errors of reading and writing problem files. Every message is one line and names what was
//! wrong and, where it is known, the line of the file.

use std::path::PathBuf;

use thiserror::Error;

use crate::error::ProblemError;

/// Why a problem file could not be read or written.
#[derive(Debug, Error)]
pub enum IoError {
    /// The operating system refused (missing file, permissions, disk full, ...).
    #[error("{0}")]
    Os(std::io::Error),
    /// The file is not in the expected format at a given line.
    #[error("line {line}: {msg}")]
    Syntax {
        /// 1-based line number.
        line: usize,
        /// What was expected and what was found.
        msg: String,
    },
    /// The file ends before the data it announced.
    #[error("unexpected end of file: expected {expected}")]
    Truncated {
        /// What was still expected.
        expected: String,
    },
    /// The file parses but describes an inconsistent problem.
    #[error("invalid problem: {0}")]
    Problem(ProblemError),
    /// A valid file of a kind this crate does not handle (CSparse storage, 3D friction, ...).
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The content is neither a native nor a Siconos problem file.
    #[error("unknown problem file format: {0}")]
    UnknownFormat(String),
    /// A file with another number of entries than its problem (a warm-start sidecar's
    /// contacts).
    #[error("{found} {what}, but the problem has {expected}")]
    Count {
        /// What was counted.
        what: &'static str,
        /// Entries in the file.
        found: usize,
        /// Entries the problem has.
        expected: usize,
    },
    /// An error in a named file.
    #[error("{}: {inner}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong in it.
        inner: Box<IoError>,
    },
}

// The messages above already contain the inner error, so no `source()` is exposed: a cause
// chain printed by the CLI would otherwise repeat it.
impl From<std::io::Error> for IoError {
    fn from(e: std::io::Error) -> Self {
        IoError::Os(e)
    }
}

impl From<ProblemError> for IoError {
    fn from(e: ProblemError) -> Self {
        IoError::Problem(e)
    }
}

impl IoError {
    /// Attach a file name to this error.
    pub fn in_file(self, path: impl Into<PathBuf>) -> IoError {
        IoError::File {
            path: path.into(),
            inner: Box::new(self),
        }
    }

    pub(crate) fn syntax(line: usize, msg: impl Into<String>) -> IoError {
        IoError::Syntax {
            line,
            msg: msg.into(),
        }
    }

    pub(crate) fn truncated(expected: impl Into<String>) -> IoError {
        IoError::Truncated {
            expected: expected.into(),
        }
    }
}
