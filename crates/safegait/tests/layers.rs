//! The layers of `docs/architecture.md` hold: every module of `src/` names, in its code
//! (not its comments), only modules of its own layer or of layers below it.
//!
//! The test reads the sources: for each file, the layer is its top-level module (the first
//! directory under `src/`, or the file's stem); every `crate::NAME` path in the code
//! (grouped imports `crate::{a::x, b}` included) must name a layer at most as high.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The layers, bottom first; modules on one line share a layer.
const LAYERS: &[&[&str]] = &[
    &["util"],
    &["qp"],
    &["model"],
    &["capture"],
    &["constraints"],
    &["demos"],
    &["learn"],
    &["plan"],
    &["sim"],
    &["walk"],
    &["baselines"],
    &["apps", "error"],
    &["prelude", "lib"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("src directory")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The code of a Rust file without its comments (line, doc and block comments) and without
/// the contents of string literals.
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

fn ident_at(s: &str) -> String {
    s.chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect()
}

/// Every top-level module named by a `crate::` path in `code`.
fn named_modules(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (pos, _) in code.match_indices("crate::") {
        if pos > 0 {
            let prev = code.as_bytes()[pos - 1];
            if prev.is_ascii_alphanumeric() || prev == b'_' {
                continue; // `$crate::` in macros, `foo_crate::`
            }
        }
        let rest = code[pos + "crate::".len()..].trim_start();
        if let Some(group) = rest.strip_prefix('{') {
            // `crate::{a::x, b, c::{d, e}}`: the names at depth 0 of the group.
            let mut depth = 0;
            let mut start = true;
            for (k, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => start = true,
                    c if start && depth == 0 && !c.is_whitespace() => {
                        out.insert(ident_at(&group[k..]));
                        start = false;
                    }
                    _ => {}
                }
            }
        } else {
            out.insert(ident_at(rest));
        }
    }
    out
}

#[test]
fn every_module_imports_only_from_its_layer_or_below() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    assert!(files.len() > 50, "read {} files", files.len());
    let mut violations = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).expect("under src");
        let top = rel
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .expect("path")
            .trim_end_matches(".rs")
            .to_string();
        let Some(own) = layer_of(&top) else {
            violations.push(format!("{}: module `{top}` is in no layer", rel.display()));
            continue;
        };
        let code = code_only(&std::fs::read_to_string(f).expect("read"));
        for m in named_modules(&code) {
            match layer_of(&m) {
                Some(l) if l <= own => {}
                Some(_) => violations.push(format!(
                    "{}: `{top}` imports `crate::{m}`, a higher layer",
                    rel.display()
                )),
                None => violations.push(format!(
                    "{}: `crate::{m}` is in no layer of this test",
                    rel.display()
                )),
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn the_scanner_sees_grouped_imports_and_skips_comments() {
    let code = code_only(
        "use crate::{model::Eta, plan::{Plan, Planner}};\n// crate::apps::x\n/* crate::walk */ let s = \"crate::sim\"; crate::qp::x();",
    );
    let got: Vec<String> = named_modules(&code).into_iter().collect();
    assert_eq!(got, ["model", "plan", "qp"]);
}

#[test]
fn the_layers_are_the_crates_top_level_modules() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(src.join("lib.rs")).expect("lib.rs");
    for line in lib.lines() {
        let line = line.trim();
        if let Some(name) = line
            .strip_prefix("pub mod ")
            .or_else(|| line.strip_prefix("mod "))
        {
            let name = name.trim_end_matches(';');
            assert!(layer_of(name).is_some(), "module `{name}` is in no layer");
        }
    }
}
