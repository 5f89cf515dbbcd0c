//! The `index.html` of `plan --task task2 --out` and of `walk --out` in a real browser:
//! Debian's headless Chromium loads each page from disk (offline), the test checks that no
//! console message was logged (errors, uncaught exceptions), that the page's own check
//! found every figure drawn with a non-zero size, and keeps a screenshot as a test artifact
//! under `target/test-artifacts/`.
//!
//! Chromium is installed by `scripts/ci-setup`. Without it the test is skipped with a
//! message, except in CI (`CI` set), where a missing browser fails the test.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const CHROMIUM: &str = "/usr/bin/chromium";

fn chromium() -> Option<PathBuf> {
    let p = std::env::var_os("SAFEGAIT_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(CHROMIUM));
    if p.exists() {
        return Some(p);
    }
    if std::env::var_os("CI").is_some() {
        panic!(
            "CI is set but {} is missing: run scripts/ci-setup (apt-get install chromium)",
            p.display()
        );
    }
    eprintln!(
        "SKIPPED: headless Chromium not found at {} (install it with scripts/ci-setup, or set SAFEGAIT_CHROMIUM)",
        p.display()
    );
    None
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("safegait-browser-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn artifacts() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    let d = target.join("test-artifacts");
    std::fs::create_dir_all(&d).expect("create target/test-artifacts");
    d
}

fn safegait(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_safegait"))
        .args(args)
        .output()
        .expect("run safegait");
    assert!(
        out.status.success(),
        "safegait {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Headless Chromium with the flags of Debian's package, a fresh profile, on `page`.
fn browser(bin: &Path, profile: &Path, extra: &[&str], page: &Path) -> Output {
    let url = format!(
        "file://{}",
        page.canonicalize().expect("page path").display()
    );
    Command::new(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            &format!("--user-data-dir={}", profile.display()),
        ])
        .args(extra)
        .arg(url)
        .output()
        .expect("run chromium")
}

/// The value of `attr` in the `<div id="selfcheck" ...>` tag of a dumped DOM.
fn selfcheck_attr(dom: &str, attr: &str) -> Option<String> {
    let start = dom.find("<div id=\"selfcheck\"")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let key = format!("{attr}=\"");
    let i = tag.find(&key)? + key.len();
    Some(tag[i..i + tag[i..].find('"')?].to_string())
}

/// Width and height of a PNG from its header.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 24 && &bytes[1..4] == b"PNG", "not a PNG");
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

fn check_page(bin: &Path, dir: &Path, shot: &str, height: u32) {
    let page = dir.join("index.html");
    let html = std::fs::read_to_string(&page).expect("index.html written");
    // Self-contained: nothing to fetch (the SVG namespace is a name, not a load).
    for bad in ["<link", "src=\"http", "href=\"http", "@import", "url(http"] {
        assert!(!html.contains(bad), "{} refers to {bad}", page.display());
    }
    // Every SVG file of the run is a figure of the page: counted independently of the page.
    let svg_files = std::fs::read_dir(dir)
        .expect("list out dir")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "svg"))
        })
        .count();
    assert!(svg_files > 0, "no figures in {}", dir.display());
    assert_eq!(
        html.matches("<figure class=\"plot\"").count(),
        svg_files,
        "every figure inline"
    );

    let profile = tmp(&format!("profile-{shot}"));
    let out = browser(
        bin,
        &profile,
        &[
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=10000",
            "--dump-dom",
        ],
        &page,
    );
    let dom = String::from_utf8_lossy(&out.stdout);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "chromium failed: {log}");
    let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(
        console.is_empty(),
        "console messages on {}: {console:#?}",
        page.display()
    );
    assert_eq!(
        selfcheck_attr(&dom, "data-status").as_deref(),
        Some("ok"),
        "page check: bad figures {:?}, errors {:?}",
        selfcheck_attr(&dom, "data-bad"),
        selfcheck_attr(&dom, "data-errors")
    );
    assert_eq!(
        selfcheck_attr(&dom, "data-rendered"),
        Some(svg_files.to_string()),
        "every figure rendered with a non-zero size"
    );

    let png = artifacts().join(format!("{shot}.png"));
    let _ = std::fs::remove_file(&png);
    let out = browser(
        bin,
        &profile,
        &[
            "--hide-scrollbars",
            &format!("--window-size=1400,{height}"),
            "--virtual-time-budget=10000",
            &format!("--screenshot={}", png.display()),
        ],
        &page,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&png).expect("screenshot written");
    assert_eq!(png_size(&bytes), (1400, height));
    assert!(bytes.len() > 50_000, "a screenshot of a blank page?");
    let _ = std::fs::remove_dir_all(&profile);
}

#[test]
fn plan_and_walk_reports_render_in_headless_chromium() {
    let Some(bin) = chromium() else { return };
    let plan = tmp("plan");
    safegait(&["plan", "--task", "task2", "--out", plan.to_str().unwrap()]);
    check_page(&bin, &plan, "plan_task2_index", 6000);
    let walk = tmp("walk");
    safegait(&["walk", "--out", walk.to_str().unwrap()]);
    check_page(&bin, &walk, "walk_stairs_index", 5200);
    let _ = std::fs::remove_dir_all(&plan);
    let _ = std::fs::remove_dir_all(&walk);
}
