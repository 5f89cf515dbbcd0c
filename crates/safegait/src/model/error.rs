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

/// A number as messages print it: at most 6 significant digits (`0.7`, `0.123457`,
/// `1250`), in scientific notation outside `[1e-3, 1e7)` (`1e300`, `2.5e-6`), and `NaN`,
/// `inf`, `-inf` as such, so that no message prints hundreds of digits for a value that was
/// typed as `1e300`.
pub fn num(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e7).contains(&a) {
        // 6 significant digits, trailing zeros dropped.
        let digits = (5 - a.log10().floor() as i32).clamp(0, 9) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.5e}");
        match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') {
                    m.trim_end_matches('0').trim_end_matches('.')
                } else {
                    m
                };
                format!("{m}e{e}")
            }
            None => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_print_with_a_sensible_precision() {
        let cases = [
            (0.7, "0.7"),
            (0.8, "0.8"),
            (-0.0265, "-0.0265"),
            (0.123456789, "0.123457"),
            (0.009501081999999994, "0.00950108"),
            (1250.0, "1250"),
            (1e9, "1e9"),
            (1e300, "1e300"),
            (-2.5e-6, "-2.5e-6"),
            (1.0 / 3.0 * 1e-5, "3.33333e-6"),
            (0.0, "0"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for (v, want) in cases {
            assert_eq!(num(v), want, "{v:e}");
        }
    }
}
