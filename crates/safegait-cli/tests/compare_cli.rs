//! `safegait compare` as a user runs it: the JSON keys of every method, the files of `--out`,
//! determinism of everything but the clock, and the refusals of bad options (exit code 2).
//! Nothing here checks speed.

use std::path::PathBuf;
use std::process::{Command, Output};

const METHODS: [&str; 5] = ["lc_kmp", "vanilla_lmpc", "lmpc_safe", "nmpc_sqp", "lqr_dcm"];

fn safegait(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_safegait"))
        .args(args)
        .output()
        .expect("run safegait")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "safegait-compare-cli-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON object ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn compare_json_reports_every_method_under_its_name() {
    let v = json(&safegait(&["compare", "--task", "task2", "--json"]));
    assert_eq!(v["task"], "task2");
    assert_eq!(num(&v["horizon_s"]), 1.4);
    assert_eq!(num(&v["interval_s"]), 0.025);
    for key in METHODS {
        let m = &v[key];
        assert!(m.is_object(), "{key} missing");
        assert!(m["error"].is_null(), "{key} failed: {}", m["error"]);
        assert!(m["solver"].is_string());
        // Safety: the yes/no agrees with the worst violation and the judge's tolerance.
        let safe = m["safety"]["zero_step_capturable"].as_bool().expect("bool");
        let worst = num(&m["safety"]["worst_violation_m"]);
        assert!(worst >= 0.0);
        assert_eq!(safe, worst <= 1e-6, "{key}: {}", m["safety"]);
        assert_eq!(m["safe"], m["safety"]["zero_step_capturable"]);
        // DCM errors: max >= mean >= 0 per axis.
        for a in 0..2 {
            let mx = num(&m["dcm_error_second_step_m"]["max"][a]);
            let mean = num(&m["dcm_error_second_step_m"]["mean"][a]);
            assert!(mx >= mean && mean >= 0.0, "{key} axis {a}: {mx} {mean}");
        }
        // Timing over at least 20 runs, min <= median <= max, and the ratio to LC-KMP.
        let t = &m["time_ms"];
        assert!(t["runs"].as_u64().expect("runs") >= 20, "{key}");
        let (lo, med, hi) = (num(&t["min"]), num(&t["median"]), num(&t["max"]));
        assert!(0.0 < lo && lo <= med && med <= hi, "{key}: {t}");
        let lc = num(&v["lc_kmp"]["time_ms"]["median"]);
        let ratio = num(&m["time_ratio_to_lc_kmp"]);
        assert!(
            (ratio - med / lc).abs() <= 1e-12 * ratio.abs().max(1.0),
            "{key}"
        );
        assert!(m["paper"].is_object());
    }
    assert_eq!(num(&v["lc_kmp"]["time_ratio_to_lc_kmp"]), 1.0);
    assert_eq!(v["lc_kmp"]["time_mode"], "cold");
    assert!(v["lc_kmp"]["time_warm_ms"]["median"].is_number());
    assert!(v["lc_kmp"]["time_stages_ms"]["qp"].is_number());
    // The paper's Table V beside ours.
    assert_eq!(num(&v["lmpc_safe"]["paper"]["time_s"][0]), 2.67);
    assert_eq!(v["vanilla_lmpc"]["paper"]["safety"], false);
    // Three claims, each with a verdict and the numbers behind it.
    let claims = v["claims"].as_array().expect("claims");
    assert_eq!(claims.len(), 3);
    for c in claims {
        let verdict = c["verdict"].as_str().expect("verdict");
        assert!(
            ["holds", "does_not_hold", "undetermined"].contains(&verdict),
            "{verdict}"
        );
        assert!(!c["evidence"].as_str().unwrap_or("").is_empty());
    }
    // Claim 1 is decided by the vanilla LMPC's safety.
    let vanilla_safe = v["vanilla_lmpc"]["safe"].as_bool().expect("bool");
    let c1 = claims
        .iter()
        .find(|c| c["id"] == "vanilla_violates_zero_step")
        .expect("claim 1");
    assert_eq!(
        c1["verdict"],
        if vanilla_safe {
            "does_not_hold"
        } else {
            "holds"
        }
    );
}

#[test]
fn compare_out_writes_the_tables_figures_and_trajectories() {
    let dir = tmp("out");
    let out = safegait(&[
        "compare",
        "--task",
        "task1",
        "--out",
        dir.to_str().expect("utf-8 path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("| Method | Solver |"), "{stdout}");
    // compare.md, compare.json, compare.csv, trajectories.csv, two figures, index.html.
    assert!(stdout.contains("wrote 7 files"), "{stdout}");
    let md = std::fs::read_to_string(dir.join("compare.md")).expect("compare.md");
    for label in [
        "| vanilla LMPC [43] | QP |",
        "| LMPC [9] | QP |",
        "| NMPC [44] | SQP |",
        "| LQR-DCM [30] |",
        "| LC-KMP (ours) | QP |",
    ] {
        assert!(md.contains(label), "{label} missing from compare.md");
    }
    assert!(md.contains("Claims (task1)"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).expect("json"))
            .expect("compare.json parses");
    for key in METHODS {
        assert!(v[key].is_object(), "{key}");
    }
    for fig in ["fig10_com.svg", "fig11_dcm.svg"] {
        let svg = std::fs::read_to_string(dir.join(fig)).expect("svg");
        assert!(svg.starts_with("<svg"), "{fig}");
        for label in ["LC-KMP (ours)", "NMPC [44]", "LQR-DCM [30]"] {
            assert!(svg.contains(label), "{fig} has no {label}");
        }
    }
    let fig11 = std::fs::read_to_string(dir.join("fig11_dcm.svg")).expect("svg");
    assert!(fig11.contains("desired DCM"));
    let csv = std::fs::read_to_string(dir.join("trajectories.csv")).expect("csv");
    let header = csv.lines().find(|l| !l.starts_with('#')).expect("header");
    for key in METHODS {
        assert!(header.contains(&format!("{key}_dcm_y")), "{header}");
    }
    // 1 ms grid over [0, 2T] plus the units line and the header.
    assert!(csv.starts_with("# units: t s,"));
    assert_eq!(csv.lines().count(), 2 + 1401);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_is_deterministic_except_for_the_clock() {
    let a = json(&safegait(&["compare", "--task", "task1", "--json"]));
    let b = json(&safegait(&["compare", "--task", "task1", "--json"]));
    for key in METHODS {
        for field in [
            "safety",
            "dcm_error_second_step_m",
            "final_velocity_mps",
            "cop_outside_support_max_m",
            "stats",
        ] {
            assert_eq!(a[key][field], b[key][field], "{key}.{field}");
        }
    }
}

#[test]
fn compare_refuses_bad_options_with_exit_code_2() {
    for (args, needle) in [
        (vec!["compare", "--task", "task3"], "task3"),
        (vec!["compare", "--task", "task1", "--runs", "5"], "20"),
        (vec!["compare", "--task", "task1", "--rows", "some"], "lazy"),
    ] {
        let out = safegait(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?} printed on stdout");
    }
}

#[test]
fn compare_walk_reports_fell_and_stopped_per_method_and_scenario() {
    let out = safegait(&["compare", "--walk", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    assert_eq!(v["mode"], "closed_loop");
    for sc in ["coman-brake", "coman-push"] {
        for key in ["lc_kmp", "lqr_dcm", "nmpc_sqp", "vanilla_lmpc"] {
            let m = &v["scenarios"][sc][key];
            for field in [
                "fell",
                "stopped",
                "final_speed_mps",
                "violation_max_grid",
                "violation_max_dense",
                "cop_outside_support_max_m",
                "plan_ms_median",
            ] {
                assert!(m.get(field).is_some(), "{sc}.{key}.{field} missing");
            }
            assert!(m["fell"].is_boolean() && m["stopped"].is_boolean());
            assert!(!(m["fell"] == true && m["stopped"] == true), "{sc}.{key}");
            // The robust task also bisects the largest push of its kind.
            let sweep = m["largest_push_survived_Ns"].as_f64();
            assert_eq!(sweep.is_some(), sc == "coman-push", "{sc}.{key}");
            assert!(
                sweep.is_none_or(|j| (0.0..=40.0).contains(&j)),
                "{sc}.{key}"
            );
        }
    }
    // The Markdown form: one table per scenario, a row per method.
    let out = safegait(&["compare", "--walk"]);
    assert!(out.status.success());
    let md = String::from_utf8_lossy(&out.stdout);
    assert_eq!(md.matches("| method | fell | stopped |").count(), 2, "{md}");
    for label in [
        "LQR-DCM [30]",
        "NMPC [44]",
        "vanilla LMPC [43]",
        "LC-KMP (ours)",
    ] {
        assert_eq!(md.matches(label).count(), 2, "{md}");
    }
}

#[test]
fn compare_needs_a_task_or_walk() {
    let out = safegait(&["compare"]);
    assert_eq!(out.status.code(), Some(2));
    let out = safegait(&["compare", "--walk", "--task", "task1"]);
    assert_eq!(out.status.code(), Some(2));
}
