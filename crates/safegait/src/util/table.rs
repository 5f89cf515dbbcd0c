//! CSV text read and written with the `csv` crate (and serde), in one house format:
//!
//! ```text
//! # units: t s, cx m, phase -, left_contact -
//! t,cx,phase,left_contact
//! 0.000,0.000000,ds1,true
//! ```
//!
//! * optional comment lines starting with `#`; every file the project writes starts with a
//!   units line, `# units: ` and `name unit` for every column in order (`-` for text,
//!   flags, counts and ids), so that `pandas.read_csv(path, comment="#")` reads it;
//! * one header row naming the columns, then one row per record;
//! * numbers with a fixed precision ([`Cell::Fixed`], [`Cell::Sci`]), so that the same
//!   inputs always give the same bytes; a rounded negative zero is written without its sign;
//! * booleans as `true` / `false` (the one convention of every file).

use serde::ser::{Serialize, Serializer};

/// One value of a CSV row, with the format it is written in.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A number with this many decimals (`{:.N}`).
    Fixed(f64, usize),
    /// A number in scientific notation with this many decimals (`{:.Ne}`).
    Sci(f64, usize),
    /// An integer.
    Int(i64),
    /// Text (quoted by the writer only when it must be).
    Text(String),
    /// A flag: `true` or `false`.
    Bool(bool),
}

impl Cell {
    /// The text of the cell.
    pub fn text(&self) -> String {
        match self {
            Cell::Fixed(v, n) => fixed(*v, *n),
            Cell::Sci(v, n) => format!("{v:.n$e}"),
            Cell::Int(i) => i.to_string(),
            Cell::Text(s) => s.clone(),
            Cell::Bool(b) => b.to_string(),
        }
    }
}

/// `v` with `decimals` decimals, without a negative sign on a rounded zero.
pub fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].bytes().all(|b| b == b'0' || b == b'.') {
        s[1..].to_string()
    } else {
        s
    }
}

impl Serialize for Cell {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.text())
    }
}

/// A shorthand: `v` with `n` decimals.
pub fn f(v: f64, n: usize) -> Cell {
    Cell::Fixed(v, n)
}

/// A shorthand: text.
pub fn s(v: impl Into<String>) -> Cell {
    Cell::Text(v.into())
}

/// The 9 columns of the CoM state `eta = [c, dc, ddc]` with their units.
pub const ETA_UNITS: [(&str, &str); 9] = [
    ("cx", "m"),
    ("cy", "m"),
    ("cz", "m"),
    ("dcx", "m/s"),
    ("dcy", "m/s"),
    ("dcz", "m/s"),
    ("ddcx", "m/s^2"),
    ("ddcy", "m/s^2"),
    ("ddcz", "m/s^2"),
];

/// The units line of `columns` (`(name, unit)`), without the line break.
pub fn units_line(columns: &[(&str, &str)]) -> String {
    let parts: Vec<String> = columns.iter().map(|(n, u)| format!("{n} {u}")).collect();
    format!("# units: {}", parts.join(", "))
}

/// A CSV file being written into memory: comment lines, the units line, the header, then
/// the rows given to [`CsvText::row`].
pub struct CsvText {
    w: csv::Writer<Vec<u8>>,
    width: usize,
}

impl CsvText {
    /// A file with `columns` (`(name, unit)`).
    pub fn new(columns: &[(&str, &str)]) -> Self {
        Self::with_comments(&[], columns)
    }

    /// A file whose first lines are the `comments` (each written as `# text`), then the
    /// units line and the header.
    pub fn with_comments(comments: &[&str], columns: &[(&str, &str)]) -> Self {
        let mut buf = Vec::with_capacity(4096);
        for c in comments {
            let clean: String = c
                .chars()
                .map(|ch| if ch.is_control() { ' ' } else { ch })
                .collect();
            buf.extend_from_slice(format!("# {clean}\n").as_bytes());
        }
        buf.extend_from_slice(units_line(columns).as_bytes());
        buf.push(b'\n');
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(buf);
        // Writing into memory cannot fail.
        let _ = w.write_record(columns.iter().map(|(n, _)| *n));
        CsvText {
            w,
            width: columns.len(),
        }
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Append one row (any serde sequence or tuple of values, e.g. a `Vec<Cell>`).
    pub fn row<R: Serialize>(&mut self, row: R) {
        let _ = self.w.serialize(row);
    }

    /// The text.
    pub fn finish(self) -> String {
        let bytes = self.w.into_inner().unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }
}

/// A record read from CSV text: its 1-based line and its fields (trimmed).
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Line of the record in the text.
    pub line: usize,
    /// Fields, trimmed of spaces.
    pub fields: Vec<String>,
}

/// The records of CSV text, skipping blank lines and comment lines (`#` first, after any
/// spaces), with the line of each. A byte-order mark at the start is ignored. `Err` gives
/// the line and the message of text the `csv` reader cannot read.
pub fn read_records(text: &str) -> Result<Vec<Record>, (usize, String)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // Comment and blank lines become a one-field record `#` that is skipped below (not left
    // to the reader's `comment` option or its skipping of blank lines, after which it
    // reports the line where the skipping began), so that every record keeps its line.
    let mut clean = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let body = line.trim_end_matches(['\n', '\r']);
        if body.trim().is_empty() || body.trim_start().starts_with('#') {
            clean.push('#');
            clean.push_str(&line[body.len()..]);
        } else {
            clean.push_str(line);
        }
    }
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(clean.as_bytes());
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize).unwrap_or(0);
            (line, e.to_string())
        })?;
        let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
        let fields: Vec<String> = rec.iter().map(|f| f.to_string()).collect();
        if fields.iter().all(|f| f.is_empty()) || fields.first().is_some_and(|f| f.starts_with('#'))
        {
            continue;
        }
        out.push(Record { line, fields });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_units_header_and_fixed_numbers() {
        let mut c = CsvText::new(&[("t", "s"), ("name", "-"), ("ok", "-")]);
        c.row(vec![f(-0.0001, 3), s("a,b"), Cell::Bool(true)]);
        c.row((f(1.0, 3), s("x"), Cell::Bool(false)));
        assert_eq!(
            c.finish(),
            "# units: t s, name -, ok -\nt,name,ok\n0.000,\"a,b\",true\n1.000,x,false\n"
        );
    }

    #[test]
    fn reads_lines_comments_blanks_and_quotes() {
        let text = "\u{feff}# c\nt, x\n\n  # indented comment\n1,\"a,b\"\n2,3,4\n";
        let r = read_records(text).expect("reads");
        let lines: Vec<usize> = r.iter().map(|r| r.line).collect();
        assert_eq!(lines, vec![2, 5, 6]);
        assert_eq!(r[1].fields, vec!["1", "a,b"]);
        assert_eq!(r[2].fields.len(), 3);
    }
}
