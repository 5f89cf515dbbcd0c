//! Demonstration CSV files (docs/method.md section 9).
//!
//! Format: optional comment lines starting with `#` (and blank lines) anywhere, one header
//! row naming the columns, then one row per sample. The columns are either the full state
//! `t,cx,cy,cz,dcx,dcy,dcz,ddcx,ddcy,ddcz` (s, m, m/s, m/s^2) or positions only
//! `t,cx,cy,cz`, in any order. From positions only, velocities and accelerations are
//! estimated by a local quadratic least-squares fit ([`estimate_derivatives`]).
//!
//! Values are written with 9 decimals (`{:.9}`: 1 ns, 1 nm, ...), so that the same
//! demonstration always gives the same bytes, under a units line (`# units: t s, cx m, ...`,
//! [`crate::util::table`]); files are read with or without it.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::model::limits::DEMO_VALUE_RANGE;
use crate::model::state::{ETA_COLUMNS, Eta};
use crate::model::toml_util::read_text;
use crate::model::{InputError, num};
use crate::util::table::{CsvText, fixed, read_records};

use super::Demonstration;

/// Fewest samples a demonstration may have.
pub const MIN_SAMPLES: usize = 10;

/// Window (samples) of the local polynomial fit used to estimate derivatives from positions.
pub const DERIVATIVE_WINDOW: usize = 7;

/// A parsed file: the demonstration and the 1-based line of every data row (for located
/// errors in later checks).
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedCsv {
    /// The demonstration.
    pub demo: Demonstration,
    /// Line of each sample in the file.
    pub lines: Vec<usize>,
    /// True if the file gave positions only (derivatives were estimated).
    pub estimated_derivatives: bool,
}

/// Read a demonstration file; its name is the file stem. Errors name the file, the line and
/// the column.
pub fn read_demo_csv(path: &Path) -> Result<Demonstration, InputError> {
    read_demo_csv_located(path).map(|p| p.demo)
}

/// [`read_demo_csv`], keeping the line of every sample.
pub fn read_demo_csv_located(path: &Path) -> Result<ParsedCsv, InputError> {
    let text = read_text(path)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "demo".to_string());
    parse_demo_csv(&text, &name).map_err(|e| e.in_file(path))
}

/// Column names accepted in a header, index into `[t, eta...]`.
fn column_index(name: &str) -> Option<usize> {
    if name == "t" {
        return Some(0);
    }
    ETA_COLUMNS.iter().position(|c| *c == name).map(|i| i + 1)
}

const EXPECTED: &str = "t,cx,cy,cz,dcx,dcy,dcz,ddcx,ddcy,ddcz or t,cx,cy,cz";

/// Parse demonstration CSV text (no file attached to errors; the caller adds it).
pub fn parse_demo_csv(text: &str, name: &str) -> Result<ParsedCsv, InputError> {
    // Column slot (0 = t, 1..=9 = eta) of each field, and the header's line.
    let mut header: Option<(usize, Vec<usize>, Vec<String>)> = None;
    let mut t: Vec<f64> = Vec::new();
    let mut rows: Vec<[f64; 10]> = Vec::new();
    let mut lines: Vec<usize> = Vec::new();
    let records = read_records(text).map_err(|(line, msg)| {
        InputError::new(format!("not readable as CSV: {msg}")).at_line(line)
    })?;
    for rec in &records {
        let line_no = rec.line;
        let fields: Vec<&str> = rec.fields.iter().map(|f| f.as_str()).collect();
        let Some((header_line, slots, names)) = &header else {
            header = Some(parse_header(&fields, line_no)?);
            continue;
        };
        if fields.len() != slots.len() {
            let err = InputError::new(format!(
                "expected {} fields as in the header on line {header_line} ({}), got {}",
                slots.len(),
                names.join(","),
                fields.len()
            ))
            .at_line(line_no);
            return Err(if fields.len() < slots.len() {
                err.with_field(names[fields.len()].clone())
            } else {
                err.with_field(format!("column {}", slots.len() + 1))
            });
        }
        let mut row = [0.0f64; 10];
        for (col, (field, &slot)) in fields.iter().zip(slots.iter()).enumerate() {
            let cname = &names[col];
            let v: f64 = field.parse().map_err(|_| {
                InputError::field(
                    cname.clone(),
                    format!("column {}: expected a number, got {field:?}", col + 1),
                )
                .at_line(line_no)
            })?;
            if !v.is_finite() {
                return Err(InputError::field(
                    cname.clone(),
                    format!("column {}: must be a finite number, got {field}", col + 1),
                )
                .at_line(line_no));
            }
            if !DEMO_VALUE_RANGE.contains(v, 0.0) {
                return Err(InputError::field(
                    cname.clone(),
                    format!(
                        "column {}: a time or CoM position, velocity or acceleration must lie in [{}, {}] (s, m, m/s, m/s^2), got {}",
                        col + 1,
                        num(DEMO_VALUE_RANGE.min),
                        num(DEMO_VALUE_RANGE.max),
                        num(v)
                    ),
                )
                .at_line(line_no));
            }
            row[slot] = v;
        }
        if let (Some(&prev), Some(&prev_line)) = (t.last(), lines.last())
            && row[0] <= prev
        {
            return Err(InputError::field(
                "t",
                format!(
                    "time must increase strictly: {} s after {} s on line {prev_line}",
                    num(row[0]),
                    num(prev)
                ),
            )
            .at_line(line_no));
        }
        t.push(row[0]);
        rows.push(row);
        lines.push(line_no);
    }
    let Some((_, slots, _)) = header else {
        return Err(InputError::new(format!(
            "empty file: expected a header row `{EXPECTED}` and at least {MIN_SAMPLES} samples"
        )));
    };
    if rows.len() < MIN_SAMPLES {
        let err = InputError::new(format!(
            "a demonstration needs at least {MIN_SAMPLES} samples, got {}",
            rows.len()
        ));
        return Err(match lines.last() {
            Some(&l) => err.at_line(l),
            None => err,
        });
    }
    let full = slots.len() == 10;
    let mut eta: Vec<Eta> = rows.iter().map(|r| Eta::from_fn(|i, _| r[i + 1])).collect();
    if !full {
        fill_derivatives(&t, &mut eta, |e, k| e.at_line(lines[k]))?;
    }
    Ok(ParsedCsv {
        demo: Demonstration {
            name: name.to_string(),
            t,
            eta,
        },
        lines,
        estimated_derivatives: !full,
    })
}

fn parse_header(
    fields: &[&str],
    line_no: usize,
) -> Result<(usize, Vec<usize>, Vec<String>), InputError> {
    let mut slots = Vec::with_capacity(fields.len());
    let mut names = Vec::with_capacity(fields.len());
    let mut seen = [false; 10];
    for (col, raw) in fields.iter().enumerate() {
        let name = raw.trim_matches('"').trim();
        let Some(slot) = column_index(name) else {
            let err = if name.parse::<f64>().is_ok() {
                InputError::field(
                    format!("column {}", col + 1),
                    format!(
                        "expected a header row naming the columns ({EXPECTED}), got the number \
                         {name}"
                    ),
                )
            } else {
                InputError::field(
                    name.to_string(),
                    format!(
                        "column {}: unknown column {name:?}; expected {EXPECTED}",
                        col + 1
                    ),
                )
            };
            return Err(err.at_line(line_no));
        };
        if seen[slot] {
            return Err(InputError::field(
                name.to_string(),
                format!("column {}: column {name:?} appears twice", col + 1),
            )
            .at_line(line_no));
        }
        seen[slot] = true;
        slots.push(slot);
        names.push(name.to_string());
    }
    let all_names: Vec<&str> = std::iter::once("t")
        .chain(ETA_COLUMNS.iter().copied())
        .collect();
    // Positions are required; derivatives are all present or all absent.
    let any_derivative = seen[4..].iter().any(|s| *s);
    let required = if any_derivative { 10 } else { 4 };
    if let Some(missing) = (0..required).find(|&s| !seen[s]) {
        let hint = if any_derivative {
            "give all 9 state columns, or positions only (t,cx,cy,cz)"
        } else {
            "expected at least t,cx,cy,cz"
        };
        return Err(InputError::field(
            all_names[missing].to_string(),
            format!("missing column {:?}: {hint}", all_names[missing]),
        )
        .at_line(line_no));
    }
    Ok((line_no, slots, names))
}

/// Velocities and accelerations of `eta` from its positions, as for a positions-only file:
/// [`estimate_derivatives`] per axis with [`DERIVATIVE_WINDOW`], then every estimate checked
/// for being finite. `at(error, k)` locates an error at sample `k` (0-based), e.g. with the
/// sample's line in a file.
pub fn fill_derivatives(
    t: &[f64],
    eta: &mut [Eta],
    at: impl Fn(InputError, usize) -> InputError,
) -> Result<(), InputError> {
    for axis in 0..3 {
        let x: Vec<f64> = eta.iter().map(|e| e[axis]).collect();
        let (v, a) = estimate_derivatives(t, &x, DERIVATIVE_WINDOW)?;
        for (k, e) in eta.iter_mut().enumerate() {
            e[3 + axis] = v[k];
            e[6 + axis] = a[k];
        }
    }
    // Finite positions can still give non-finite estimates (values near the largest
    // double, or times closer than round-off): refuse them where they occur.
    for (k, e) in eta.iter().enumerate() {
        if let Some(i) = (3..9).find(|&i| !e[i].is_finite()) {
            return Err(at(
                InputError::field(
                    ETA_COLUMNS[i],
                    format!(
                        "the {} estimated from the positions is not finite here: expected positions in metres and times in seconds spaced well above round-off",
                        if i < 6 { "velocity" } else { "acceleration" }
                    ),
                ),
                k,
            ));
        }
    }
    Ok(())
}

/// A demonstration from rows of samples held in memory (a NumPy array from the Python
/// package, a log of your own), checked as a CSV file is: each row is either the full
/// state `[t, cx, cy, cz, dcx, dcy, dcz, ddcx, ddcy, ddcz]` (10 values: s, m, m/s, m/s^2)
/// or positions only `[t, cx, cy, cz]` (4 values; velocities and accelerations are then
/// estimated exactly as for a positions-only file, [`fill_derivatives`]). At least
/// [`MIN_SAMPLES`] rows, finite values, strictly increasing time. An error names the column
/// in `field` and the 1-based row in `line`.
pub fn demonstration_from_rows(name: &str, rows: &[&[f64]]) -> Result<Demonstration, InputError> {
    let width = rows.first().map_or(10, |r| r.len());
    if width != 10 && width != 4 {
        return Err(InputError::new(format!(
            "a row must hold 10 values (t, c, dc, ddc) or 4 (t, c), got {width}"
        ))
        .at_line(1));
    }
    if rows.len() < MIN_SAMPLES {
        return Err(InputError::new(format!(
            "a demonstration needs at least {MIN_SAMPLES} samples, got {}",
            rows.len()
        )));
    }
    let names: Vec<&str> = std::iter::once("t")
        .chain(ETA_COLUMNS.iter().copied())
        .collect();
    let mut t = Vec::with_capacity(rows.len());
    let mut eta = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        if row.len() != width {
            return Err(InputError::new(format!(
                "expected {width} values as in the first row, got {}",
                row.len()
            ))
            .at_line(k + 1));
        }
        if let Some(i) = row.iter().position(|v| !v.is_finite()) {
            return Err(InputError::field(
                names[i],
                format!("must be a finite number, got {}", row[i]),
            )
            .at_line(k + 1));
        }
        if let Some(&prev) = t.last()
            && row[0] <= prev
        {
            return Err(InputError::field(
                "t",
                format!(
                    "time must increase strictly: {} s after {} s in row {k}",
                    row[0], prev
                ),
            )
            .at_line(k + 1));
        }
        t.push(row[0]);
        let mut e = Eta::zeros();
        for i in 1..width {
            e[i - 1] = row[i];
        }
        eta.push(e);
    }
    if width == 4 {
        fill_derivatives(&t, &mut eta, |e, k| e.at_line(k + 1))?;
    }
    Ok(Demonstration {
        name: name.to_string(),
        t,
        eta,
    })
}

/// Velocities and accelerations of samples `(t_k, x_k)` by a local quadratic least-squares
/// fit over `window` consecutive samples (odd, at least 3): centred where possible, shifted
/// to one side at the ends so that it always holds `window` samples. The fit is in the
/// actual (possibly non-uniform) times, so it is a Savitzky-Golay smoother generalised to
/// irregular sampling (Savitzky & Golay 1964): exact for quadratics, O(h^2) in the velocity
/// for smooth signals, and it averages noise over the window.
pub fn estimate_derivatives(
    t: &[f64],
    x: &[f64],
    window: usize,
) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    let n = t.len();
    if x.len() != n {
        return Err(InputError::new(format!(
            "{} times but {} values",
            n,
            x.len()
        )));
    }
    if window < 3 || window.is_multiple_of(2) {
        return Err(InputError::field(
            "window",
            format!("must be odd and at least 3, got {window}"),
        ));
    }
    if n < window {
        return Err(InputError::new(format!(
            "need at least {window} samples to estimate derivatives, got {n}"
        )));
    }
    let half = window / 2;
    let mut vel = Vec::with_capacity(n);
    let mut acc = Vec::with_capacity(n);
    for i in 0..n {
        let lo = i.saturating_sub(half).min(n - window);
        let idx = lo..lo + window;
        // Scale times by the window's mean spacing for conditioning.
        let hs = (t[lo + window - 1] - t[lo]) / (window - 1) as f64;
        if !(hs.is_finite() && hs > 0.0) {
            return Err(InputError::field(
                "t",
                format!("time must increase strictly around sample {}", i + 1),
            ));
        }
        let mut m = Matrix3::<f64>::zeros();
        let mut b = Vector3::<f64>::zeros();
        for j in idx {
            let s = (t[j] - t[i]) / hs;
            let phi = Vector3::new(1.0, s, s * s);
            m += phi * phi.transpose();
            b += phi * (x[j] - x[i]);
        }
        let Some(chol) = m.cholesky() else {
            return Err(InputError::field(
                "t",
                format!(
                    "cannot fit a quadratic around sample {}: times too close together",
                    i + 1
                ),
            ));
        };
        let c = chol.solve(&b);
        vel.push(c[1] / hs);
        acc.push(2.0 * c[2] / (hs * hs));
    }
    Ok((vel, acc))
}

/// Columns of a demonstration file with their units.
pub const DEMO_COLUMNS: [(&str, &str); 10] = [
    ("t", "s"),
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

/// The CSV text of a demonstration (full state, 9 decimals).
pub fn demo_csv_string(demo: &Demonstration) -> Result<String, InputError> {
    if demo.t.len() != demo.eta.len() {
        return Err(InputError::new(format!(
            "demonstration {:?} has {} times but {} states",
            demo.name,
            demo.t.len(),
            demo.eta.len()
        )));
    }
    let title = format!("safegait demonstration: {}", demo.name);
    let mut out = CsvText::with_comments(&[title.as_str()], &DEMO_COLUMNS);
    for (k, (t, e)) in demo.t.iter().zip(&demo.eta).enumerate() {
        if !t.is_finite() || e.iter().any(|v| !v.is_finite()) {
            return Err(InputError::new(format!(
                "demonstration {:?}: non-finite value in sample {}",
                demo.name,
                k + 1
            )));
        }
        let row: Vec<String> = std::iter::once(*t)
            .chain(e.iter().copied())
            .map(|v| fixed(v, 9))
            .collect();
        out.row(row);
    }
    Ok(out.finish())
}

/// Write a demonstration as CSV (full state, 9 decimals).
pub fn write_demo_csv(path: &Path, demo: &Demonstration) -> Result<(), InputError> {
    let text = demo_csv_string(demo).map_err(|e| e.in_file(path))?;
    std::fs::write(path, text)
        .map_err(|e| InputError::new(format!("cannot write: {e}")).in_file(path))
}
