//! Errors of the model layer: a problem with an input file or value, located as precisely
//! as the format allows (file, line, field). Every error that a user's input can cause
//! names where it came from and what was expected; the CLI prints these messages verbatim
//! and exits with code 2.

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem with an input file or value, located as precisely as the format allows.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file the value came from, if it came from a file.
    pub file: Option<PathBuf>,
    /// 1-based line in that file, if known.
    pub line: Option<usize>,
    /// The field (TOML key path like `foot.x_min_m`, CSV column name, or API field).
    pub field: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl InputError {
    /// An error with only a message.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            file: None,
            line: None,
            field: None,
            message: message.into(),
        }
    }

    /// An error about a named field.
    pub fn field(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(message).with_field(field)
    }

    /// Attach the file this error came from (keeps an existing file).
    pub fn in_file(mut self, file: impl AsRef<Path>) -> Self {
        if self.file.is_none() {
            self.file = Some(file.as_ref().to_path_buf());
        }
        self
    }

    /// Attach a 1-based line number (keeps an existing one).
    pub fn at_line(mut self, line: usize) -> Self {
        if self.line.is_none() {
            self.line = Some(line);
        }
        self
    }

    /// Attach a field name (keeps an existing one).
    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        if self.field.is_none() {
            self.field = Some(field.into());
        }
        self
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.file, self.line) {
            (Some(file), Some(line)) => write!(f, "{}:{}: ", file.display(), line)?,
            (Some(file), None) => write!(f, "{}: ", file.display())?,
            (None, Some(line)) => write!(f, "line {line}: ")?,
            (None, None) => {}
        }
        if let Some(field) = &self.field {
            write!(f, "field `{field}`: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for InputError {}
