//! The `safegait` binary as a user runs it: exit codes, JSON keys, files, error messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn safegait(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_safegait"))
        .args(args)
        .output()
        .expect("run safegait")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("safegait-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON object ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

#[test]
fn plan_task2_json_has_the_documented_keys_and_meets_the_criteria() {
    let out = safegait(&["plan", "--task", "task2", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    for key in [
        "desired_point_error_max_m",
        "desired_point_errors_m",
        "violation_max_grid",
        "violation_max_dense",
        "violation_worst",
        "dcm_error_second_step_m",
        "final_velocity_mps",
        "cop_outside_support_max_m",
        "timing_ms",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(
        v["desired_point_errors_m"].as_array().map(|a| a.len()),
        Some(4)
    );
    assert_eq!(
        v["desired_point_errors_m"][0].as_array().map(|a| a.len()),
        Some(3)
    );
    assert!(v["dcm_error_second_step_m"]["max"].as_array().is_some());
    assert!(v["dcm_error_second_step_m"]["mean"].as_array().is_some());
    assert!(
        v["timing_ms"]["learn"].as_f64().is_some() && v["timing_ms"]["plan"].as_f64().is_some()
    );
    assert!(v["desired_point_error_max_m"].as_f64().unwrap() < 3e-3);
    assert!(v["violation_max_dense"].as_f64().unwrap() <= 1e-4);
    assert!(v["cop_outside_support_max_m"].as_f64().unwrap() <= 5e-3);
    assert_eq!(v["verified"], serde_json::Value::Bool(true));
}

#[test]
fn plan_out_writes_every_file_and_they_parse() {
    let dir = tmp("out");
    let out = safegait(&["plan", "--task", "task1", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["plan.csv", "reference.csv", "footholds.csv", "report.json"] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let plan = std::fs::read_to_string(dir.join("plan.csv")).unwrap();
    let mut lines = plan.lines();
    // A units line, then the header: the first columns as they always were (t, eta, DCM,
    // CoP, phase), the new ones after them.
    let units = lines.next().unwrap();
    assert!(units.starts_with("# units: t s, cx m,"), "{units}");
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(units.split(", ").count(), header.len());
    assert_eq!(header[0], "t");
    assert_eq!(header[1 + 9 + 4], "phase");
    assert!(header.len() > 1 + 9 + 4 + 1);
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 1401, "1 ms grid over 1.4 s");
    let reference = std::fs::read_to_string(dir.join("reference.csv")).unwrap();
    assert_eq!(
        reference
            .lines()
            .find(|l| !l.starts_with('#'))
            .unwrap()
            .split(',')
            .count(),
        1 + 9 + 81
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_footholds_file_is_refused_with_its_line_and_nothing_is_written() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("f.toml");
    std::fs::write(&f, "previous = [0.0, 0.1, 0.0]\ncurrent = [0.15, -0.1, 0.0]\nnext = [0.3, 0.1, \"x\"]\nsupport = \"right\"\n").unwrap();
    let out_dir = dir.join("out");
    let out = safegait(&[
        "plan",
        "--footholds",
        f.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("f.toml:3"), "{err}");
    assert!(!out_dir.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unreachable_step_is_named_and_refused() {
    let dir = tmp("reach");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("far.toml");
    std::fs::write(&f, "previous = [0.0, 0.1, 0.0]\ncurrent = [0.15, -0.1, 0.0]\nnext = [0.9, 0.1, 0.0]\nsupport = \"right\"\n").unwrap();
    let out = safegait(&["plan", "--footholds", f.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("far.toml") && err.contains("`next`") && err.contains("length"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_robot_and_formulation_exit_2() {
    let out = safegait(&["plan", "--robot", "atlas"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("atlas"));
    let out = safegait(&["plan", "--formulation", "magic"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn the_paper_formulation_is_reported_unsafe_unless_allowed() {
    let dir = tmp("paper");
    let out = safegait(&[
        "plan",
        "--task",
        "task2",
        "--formulation",
        "paper",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(3));
    assert_eq!(json(&out)["verified"], serde_json::Value::Bool(false));
    assert!(
        !dir.exists(),
        "an unsafe plan must not be written without --allow-unsafe"
    );
    let out = safegait(&[
        "plan",
        "--task",
        "task2",
        "--formulation",
        "paper",
        "--allow-unsafe",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    assert!(Path::new(&dir).join("plan.csv").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn left_support_footholds_file_plans() {
    let dir = tmp("left");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("left.toml");
    std::fs::write(&f, "previous = [0.0, -0.1, 0.0]\ncurrent = [0.15, 0.1, 0.0]\nnext = [0.3, -0.1, 0.0]\nsupport = \"left\"\n").unwrap();
    let out = safegait(&["plan", "--footholds", f.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(json(&out)["verified"], serde_json::Value::Bool(true));
    let _ = std::fs::remove_dir_all(&dir);
}
