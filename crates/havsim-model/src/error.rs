//! Errors from reading, validating and assembling model and glove files.

use std::fmt;

/// What went wrong with a model or glove file, and where.
///
/// Displayed as `FILE:LINE: message`, the way compilers report, so that an editor can jump to it.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The file (path as given, or `<built-in NAME>` for embedded defaults).
    pub file: String,
    /// 1-based line in that file, where the format allows one to be named.
    pub line: Option<usize>,
    /// What is wrong and, where it helps, what to do.
    pub message: String,
}

impl ModelError {
    pub(crate) fn new(file: &str, line: Option<usize>, message: impl Into<String>) -> Self {
        ModelError {
            file: file.to_string(),
            line,
            message: message.into(),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}", self.file, line, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for ModelError {}

/// 1-based line number of a byte offset in `text`.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}
