//! TOML helpers shared by every file format: parse with located errors, find a key's line.

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::model::InputError;

/// A coordinate triple `[x, y, z]` (`#[serde(deserialize_with = "xyz")]`): exactly three
/// numbers. Serde's `[f64; 3]` reads the first three elements of a longer array and ignores
/// the rest (`[0.25, -0.1, 0.07, "yaw"]` was accepted), so the array is read whole and its
/// length checked; the error is serde's own `invalid length N, expected ...`, which the
/// TOML parser locates at the array's line.
pub fn xyz<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    use serde::Deserialize;
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; 3]>::try_from(v.as_slice()).map_err(|_| {
        serde::de::Error::invalid_length(v.len(), &"an array of length 3 ([x, y, z] in metres)")
    })
}

/// [`xyz`] for an optional key (`#[serde(default, deserialize_with = "xyz_opt")]`).
pub fn xyz_opt<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    xyz(d).map(Some)
}

/// Read a whole file, naming it in the error.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    std::fs::read_to_string(path)
        .map_err(|e| InputError::new(format!("cannot read: {e}")).in_file(path))
}

/// 1-based line of a byte offset in `text`.
pub fn line_of_offset(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Parse TOML into `T`; a syntax error, unknown key, missing field or wrong type is reported
/// with the file, the line and (where the parser names it) the field.
pub fn parse_toml<T: DeserializeOwned>(text: &str, path: Option<&Path>) -> Result<T, InputError> {
    toml::from_str::<T>(text).map_err(|e| {
        let mut msg = e.message().trim().to_string();
        if msg.is_empty() {
            msg = e.to_string();
        }
        // Messages that do not name the key themselves get the key of the line they are on
        // (`support = "middle"`: an unknown variant of the field `support`).
        let names_key = msg.starts_with("unknown field") || msg.starts_with("missing field");
        let mut err = InputError::new(msg);
        if let Some(span) = e.span() {
            let line = line_of_offset(text, span.start);
            err = err.at_line(line);
            if !names_key && let Some(key) = key_path_at_line(text, line) {
                err = err.with_field(key);
            }
        }
        if let Some(p) = path {
            err = err.in_file(p);
        }
        err
    })
}

/// The 1-based line on which `key` is assigned inside table `table` (`""` for the root, or a
/// dotted header such as `"step_limits"` / `"events.push"`). Arrays of tables (`[[x]]`) are
/// matched by header name; `occurrence` picks the n-th such table (0-based).
///
/// This is a plain line scanner, good for the flat files this project writes and documents;
/// it returns `None` rather than guessing when it cannot find the key.
pub fn key_line(text: &str, table: &str, occurrence: usize, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut seen = 0usize;
    let mut in_target = table.is_empty();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            let name = line
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim();
            current = name.to_string();
            if current == table {
                in_target = seen == occurrence;
                seen += 1;
            } else {
                in_target = false;
            }
            continue;
        }
        if !in_target {
            continue;
        }
        let lhs = match line.split_once('=') {
            Some((lhs, _)) => lhs.trim().trim_matches('"'),
            None => continue,
        };
        if lhs == key {
            return Some(i + 1);
        }
    }
    let _ = current;
    None
}

/// The key path (`support`, `foot.x_min_m`, `steps[1].length_m`) assigned on 1-based `line`
/// of `text`, or on the nearest line above it that assigns one (a value that spans lines);
/// `None` when the line is not inside an assignment.
pub fn key_path_at_line(text: &str, line: usize) -> Option<String> {
    let mut table = String::new();
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    let mut key = None;
    for raw in text.lines().take(line) {
        let l = raw.trim();
        if let Some(h) = l.strip_prefix("[[") {
            let name = h.split("]]").next().unwrap_or("").trim().to_string();
            let n = counts.entry(name.clone()).or_insert(0);
            table = format!("{name}[{n}]");
            *n += 1;
            key = None;
        } else if let Some(h) = l.strip_prefix('[') {
            table = h.split(']').next().unwrap_or("").trim().to_string();
            key = None;
        } else if !l.starts_with('#')
            && let Some((lhs, _)) = l.split_once('=')
        {
            key = Some(lhs.trim().trim_matches('"').to_string());
        }
    }
    let key = key?;
    Some(if table.is_empty() {
        key
    } else {
        format!("{table}.{key}")
    })
}

/// Locate an [`InputError`] about `table.key` in `text` (adds the line when found).
pub fn locate(
    err: InputError,
    text: &str,
    table: &str,
    occurrence: usize,
    key: &str,
) -> InputError {
    match key_line(text, table, occurrence, key) {
        Some(line) => err.at_line(line),
        None => err,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_keys_in_tables() {
        let text = "name = \"a\"\n[foot]\nx_min_m = 1\n\n[[step]]\nx = 1\n[[step]]\nx = 2\n";
        assert_eq!(key_line(text, "", 0, "name"), Some(1));
        assert_eq!(key_line(text, "foot", 0, "x_min_m"), Some(3));
        assert_eq!(key_line(text, "step", 1, "x"), Some(8));
        assert_eq!(key_line(text, "foot", 0, "nope"), None);
    }

    #[test]
    fn key_paths_of_lines() {
        let text = "a = 1\n[foot]\nx = [\n 1,\n]\n[[steps]]\nn = 1\n[[steps]]\nn = 2\n";
        assert_eq!(key_path_at_line(text, 1).as_deref(), Some("a"));
        assert_eq!(key_path_at_line(text, 4).as_deref(), Some("foot.x"));
        assert_eq!(key_path_at_line(text, 10).as_deref(), Some("steps[1].n"));
        assert_eq!(key_path_at_line(text, 2), None);
    }

    #[test]
    fn parse_error_has_line() {
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct S {
            a: f64,
        }
        let err = parse_toml::<S>("\n\na = \"x\"\n", Some(Path::new("f.toml"))).unwrap_err();
        assert_eq!(err.line, Some(3));
        assert!(err.to_string().starts_with("f.toml:3: "), "{err}");
        let err = parse_toml::<S>("a = 1\nb = 2\n", None).unwrap_err();
        assert_eq!(err.line, Some(2));
        assert!(err.message.contains('b'), "{err}");
    }
}
