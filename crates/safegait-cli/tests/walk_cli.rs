//! `safegait walk` and `safegait push-sweep` as a user runs them: exit codes, JSON keys,
//! files, reproducibility, and bad scenarios refused before any simulation.

use std::path::PathBuf;
use std::process::{Command, Output};

fn safegait(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_safegait"))
        .args(args)
        .output()
        .expect("run safegait")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("safegait-walk-cli-{}-{name}", std::process::id()));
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

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn walk_without_a_scenario_runs_stairs_and_prints_the_issue_keys() {
    let out = safegait(&["walk", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["scenario"], "stairs");
    assert_eq!(v["mode"], "closed_loop");
    assert_eq!(v["generator"], "lc-kmp");
    for key in [
        "fell",
        "stopped",
        "final_speed_mps",
        "violation_max_grid",
        "violation_max_dense",
        "cop_outside_support_max_m",
        "steps",
        "plans",
        "plan_ms",
        "not_capturable",
        "not_capturable_pushed",
        "not_capturable_unpushed",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    // An unpushed walk replans from capturable states only (plans chain, issue 20).
    assert_eq!(v["not_capturable_unpushed"], 0);
    assert_eq!(v["fell"], false);
    assert_eq!(v["stopped"], true);
    assert!(v["final_speed_mps"].as_f64().is_some_and(|s| s < 1e-3));
    assert!(v["violation_max_grid"].as_f64().is_some_and(|x| x <= 1e-9));
    assert!(v["violation_max_dense"].as_f64().is_some_and(|x| x <= 1e-4));
    assert!(
        v["cop_outside_support_max_m"]
            .as_f64()
            .is_some_and(|x| x <= 5e-3)
    );
    // Two flat steps, four stairs, two steps on the landing and the closing step: 9 plans,
    // one touchdown each.
    assert_eq!(v["plans"], 9);
    assert_eq!(v["steps"], 9);
    let (median, max) = (
        v["plan_ms"]["median"].as_f64().expect("median"),
        v["plan_ms"]["max"].as_f64().expect("max"),
    );
    assert!(median > 0.0 && median <= max);
}

#[test]
fn walk_out_writes_trajectory_and_plots_reproducibly() {
    let a = tmp("out-a");
    let b = tmp("out-b");
    for d in [&a, &b] {
        let out = safegait(&["walk", "coman-brake", "--out", d.to_str().expect("path")]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let header = std::fs::read_to_string(a.join("trajectory.csv")).expect("trajectory.csv");
    let first = header
        .lines()
        .find(|l| !l.starts_with('#'))
        .expect("header");
    for col in [
        "t",
        "cx",
        "cy",
        "cz",
        "dcm_x",
        "dcm_y",
        "cop_x",
        "cop_y",
        "phase",
        "left_x",
        "right_x",
        "left_contact",
    ] {
        assert!(first.split(',').any(|c| c == col), "column {col}: {first}");
    }
    for f in [
        "walk_com.svg",
        "walk_dcm.svg",
        "walk_top.svg",
        "walk_side.svg",
    ] {
        let svg = std::fs::read_to_string(a.join(f)).expect("svg");
        assert!(
            svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f}"
        );
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("walk.json")).expect("walk.json"))
            .expect("json");
    assert_eq!(v["stopped"], true);
    // Same inputs, same bytes (walk.json holds wall-clock plan times, so it is not compared).
    for f in [
        "trajectory.csv",
        "footsteps.csv",
        "plans.csv",
        "walk_com.svg",
        "walk_dcm.svg",
        "walk_top.svg",
        "walk_side.svg",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).expect("a"),
            std::fs::read(b.join(f)).expect("b"),
            "{f} differs between two runs"
        );
    }
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn open_loop_flag_switches_the_mode() {
    let out = safegait(&["walk", "coman-push", "--open-loop", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["mode"], "open_loop");
    assert_eq!(v["fell"], false);
    assert_eq!(v["stopped"], true);
    assert_eq!(v["pushes"].as_array().map(|p| p.len()), Some(1));
}

const BASE: &str = "robot = \"walker2\"\nmass_kg = 60.0\n\n[[steps]]\nkind = \"straight\"\ncount = 3\nlength_m = 0.1\n";

/// Each bad scenario: exit code 2, the field (and line) named on stderr, nothing on stdout
/// and no output directory.
#[test]
fn bad_scenarios_are_refused_before_any_simulation() {
    let cases: [(&str, String, &str); 11] = [
        (
            "count",
            "[[steps]]\nkind = \"straight\"\ncount = 1000000000\n".to_string(),
            "field `steps[0].count`",
        ),
        (
            "capture",
            format!("{BASE}\n[simulation]\ncapture_steps = 0\n"),
            "field `simulation.capture_steps`",
        ),
        (
            "hold",
            format!("{BASE}\n[simulation]\nmax_hold_s = 1e7\n"),
            "field `simulation.max_hold_s`",
        ),
        (
            "components",
            format!("{BASE}\n[skill]\ncomponents = 5000\n"),
            "field `skill.components`",
        ),
        (
            "ratio",
            format!("{BASE}double_support_ratio = 0.01\n"),
            "field `steps[0].double_support_ratio`",
        ),
        (
            "timing",
            format!("{BASE}\n[timing]\nstep_time_s = 10\n"),
            "field `timing.step_time_s`",
        ),
        (
            "position",
            format!("{BASE}\n[start]\nposition_m = [0.25, -0.1, 0.07, \"yaw\"]\n"),
            "field `start.position_m`",
        ),
        (
            "reach",
            format!("{BASE}\n[[steps]]\nkind = \"straight\"\ncount = 2\nlength_m = 0.5\n"),
            "field `steps[1].length_m`",
        ),
        (
            "height",
            format!("{BASE}\n[[height]]\nfrom_step = 3\ndz_m = 0.15\n"),
            "field `height[0].dz_m`",
        ),
        (
            "push",
            format!(
                "{BASE}\n[[push]]\ntime_s = -0.5\nimpulse_Ns = 10.0\ndirection = \"forward\"\n"
            ),
            "field `push[0].time_s`",
        ),
        ("robot", BASE.replace("walker2", "asimo"), "field `robot`"),
    ];
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).expect("dir");
    for (name, text, field) in cases {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, text).expect("write");
        let out_dir = dir.join(format!("out-{name}"));
        for cmd in ["walk", "push-sweep"] {
            let mut args = vec![cmd, file.to_str().expect("path")];
            if cmd == "walk" {
                args.extend(["--out", out_dir.to_str().expect("path")]);
            }
            args.push("--json");
            let out = safegait(&args);
            assert_eq!(out.status.code(), Some(2), "{cmd} {name}: {}", stderr(&out));
            let err = stderr(&out);
            assert!(err.contains(field), "{cmd} {name}: {err}");
            assert!(
                err.contains(&format!("{name}.toml:")),
                "{cmd} {name}: {err}"
            );
            assert!(out.stdout.is_empty(), "{cmd} {name}: stdout not empty");
            assert!(
                !out_dir.exists(),
                "{cmd} {name}: wrote {}",
                out_dir.display()
            );
        }
    }
    let out = safegait(&["walk", "no-such-scenario"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("unknown scenario"),
        "{}",
        stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn push_sweep_checks_impulses_below_its_threshold() {
    // coman-push pushed forward at 4.08 s: the bisection alone reports a threshold above a
    // push that falls (survival is not monotone once feet move). With the checks, every
    // impulse tried from half the threshold up to it survived, and one just above failed.
    let sweep = |checks: &str| {
        let out = safegait(&[
            "push-sweep",
            "coman-push",
            "--json",
            "--time",
            "4.08",
            "--directions",
            "forward",
            "--checks",
            checks,
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        json(&out)
    };
    let (plain, checked) = (sweep("0"), sweep("10"));
    assert_eq!(checked["checks"], 10);
    let ns = |v: &serde_json::Value| v["directions"]["forward"]["closed_loop_Ns"].as_f64();
    let (a, b) = (ns(&plain).expect("N s"), ns(&checked).expect("N s"));
    assert!(b < a, "the checks found a fall below {a} N s: {b}");
    let c = &checked["directions"]["forward"]["closed_loop"];
    let trials = c["trials"].as_array().expect("trials");
    let at = |t: &serde_json::Value| t["impulse_Ns"].as_f64().unwrap_or(f64::NAN);
    let below: Vec<_> = trials
        .iter()
        .filter(|t| at(t) >= 0.5 * b - 1e-9 && at(t) <= b + 1e-9)
        .collect();
    assert!(below.len() >= 10, "{} trials checked", below.len());
    assert!(below.iter().all(|t| t["survived"] == true));
    // A fall the bisection alone did not see: below its threshold.
    assert!(trials.iter().any(|t| t["survived"] == false && at(t) < a));
    let failed = c["smallest_failed_Ns"].as_f64().expect("failed");
    assert!(failed > b && failed - b <= 0.25 + 1e-9, "{b} .. {failed}");
}

#[test]
fn push_sweep_reports_closed_and_open_loop_per_direction() {
    let out = safegait(&[
        "push-sweep",
        "coman-push",
        "--json",
        "--directions",
        "forward,left",
        "--tolerance",
        "4",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["time_s"], 4.4);
    let dirs = v["directions"].as_object().expect("directions");
    assert_eq!(dirs.len(), 2);
    for (name, d) in dirs {
        for mode in ["closed_loop", "open_loop"] {
            let ns = d[format!("{mode}_Ns")].as_f64().expect("N s");
            // The scenario's own push (6 N s forward) is survived, so the boundary is above
            // zero, and the bracket above it failed.
            assert!(ns > 0.0, "{name} {mode}: {ns}");
            let failed = d[mode]["smallest_failed_Ns"].as_f64().expect("failed");
            assert!(failed > ns && failed - ns <= 4.0 + 1e-9, "{name} {mode}");
            let trials = d[mode]["trials"].as_array().expect("trials");
            assert!(trials.iter().any(|t| t["survived"] == false));
        }
    }
    assert_eq!(v["generator"], "lc_kmp");
    // A baseline sweeps the same way (`--generator`, as `walk --generator`).
    let out = safegait(&[
        "push-sweep",
        "coman-push",
        "--json",
        "--directions",
        "forward",
        "--tolerance",
        "4",
        "--generator",
        "lqr_dcm",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let b = json(&out);
    assert_eq!(b["generator"], "lqr_dcm");
    assert!(
        b["directions"]["forward"]["closed_loop_Ns"]
            .as_f64()
            .is_some()
    );
    let out = safegait(&["push-sweep", "coman-push", "--generator", "mpc"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--generator"), "{}", stderr(&out));
    // --times: the push time swept over the cycle that holds 4.4 s, and the minimum over
    // the phases.
    let out = safegait(&[
        "push-sweep",
        "coman-push",
        "--json",
        "--directions",
        "left",
        "--tolerance",
        "4",
        "--times",
        "3",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    let phases = v["phases"].as_array().expect("phases");
    assert_eq!(phases.len(), 3);
    let times: Vec<f64> = phases
        .iter()
        .map(|p| p["time_s"].as_f64().expect("t"))
        .collect();
    // COMAN's cycles last 0.8 s: three times 0.8 / 3 s apart, the cycle holding 4.4 s.
    assert!(times[0] <= 4.4 && 4.4 < times[0] + 0.8, "{times:?}");
    for w in times.windows(2) {
        assert!((w[1] - w[0] - 0.8 / 3.0).abs() <= 1e-3, "{times:?}");
    }
    for p in phases {
        let d = &p["directions"]["left"];
        assert_eq!(d["capture_ceiling_Ns"].as_array().map(|a| a.len()), Some(3));
        assert_eq!(
            d["capture_ceiling_soonest_step_Ns"]
                .as_array()
                .map(|a| a.len()),
            Some(3)
        );
    }
    let min = &v["minimum_over_phases"]["left"];
    for mode in ["closed_loop", "open_loop"] {
        let all: Vec<f64> = phases
            .iter()
            .map(|p| {
                p["directions"]["left"][format!("{mode}_Ns")]
                    .as_f64()
                    .expect("N s")
            })
            .collect();
        let lowest = all.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(min[format!("{mode}_Ns")].as_f64(), Some(lowest), "{mode}");
    }
    let out = safegait(&["push-sweep", "coman-push", "--times", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--times"), "{}", stderr(&out));
    let out = safegait(&["push-sweep", "coman-push", "--directions", "up"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--directions"), "{}", stderr(&out));
    let out = safegait(&["push-sweep", "coman-push", "--checks", "101"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--checks"), "{}", stderr(&out));
}

#[test]
fn walk_refuses_an_unknown_generator_with_exit_code_2() {
    let out = safegait(&["walk", "coman-brake", "--generator", "lqr", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("--generator"), "{err}");
    assert!(err.contains("unknown generator \"lqr\""), "{err}");
    for name in ["lc_kmp", "lqr_dcm", "nmpc_sqp"] {
        assert!(err.contains(name), "{err}");
    }
    assert!(out.stdout.is_empty(), "printed on stdout");
}

#[test]
fn walk_with_a_baseline_generator_reports_it_and_exits_by_the_outcome() {
    for name in ["lqr_dcm", "nmpc_sqp"] {
        let out = safegait(&["walk", "coman-brake", "--generator", name, "--json"]);
        let v = json(&out);
        assert_eq!(v["generator"], name);
        assert_eq!(v["scenario"], "coman-brake");
        let safe = v["stopped"] == true && v["fell"] == false;
        // Exit 0 for a safe stop, 3 for a fall or no stop, as with LC-KMP.
        assert_eq!(out.status.code(), Some(if safe { 0 } else { 3 }), "{name}");
        assert_eq!(v["skills"], 0, "{name}: a baseline learns nothing");
    }
}

#[test]
fn step_adjustment_flags_ceilings_and_adjustments_csv() {
    // A forward push the fixed footholds do not survive (see tests/step_adjust.rs).
    let dir = tmp("adjust");
    std::fs::create_dir_all(&dir).expect("dir");
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/stairs.toml"),
    )
    .expect("stairs.toml");
    let sc = dir.join("pushed.toml");
    std::fs::write(
        &sc,
        format!("{text}\n[[push]]\ntime_s = 3.15\nimpulse_Ns = 44.0\ndirection = \"forward\"\n"),
    )
    .expect("write");
    let sc = sc.to_str().expect("path");
    let out_dir = dir.join("out");
    let out = safegait(&[
        "walk",
        sc,
        "--json",
        "--out",
        out_dir.to_str().expect("out"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["stopped"], true);
    let adj = v["step_adjustments"].as_array().expect("step_adjustments");
    assert!(adj.iter().any(|a| a["adjusted"].is_array()), "{adj:?}");
    let csv = std::fs::read_to_string(out_dir.join("adjustments.csv")).expect("csv");
    let mut lines = csv.lines();
    let units = lines.next().expect("units");
    assert!(units.starts_with("# units: cycle -, t_s s"), "{units}");
    let header = lines.next().expect("header");
    assert!(header.starts_with("cycle,t_s,trigger,foothold"), "{header}");
    // One record per decision (the reason is quoted and holds no line break).
    assert_eq!(lines.count(), adj.len(), "one row per decision");
    // Without step adjustment the same push is a fall (exit code of an unsafe walk).
    let out = safegait(&["walk", sc, "--json", "--no-step-adjustment"]);
    let v = json(&out);
    assert_eq!(v["fell"], true);
    assert_eq!(v["step_adjustments"].as_array().map(|a| a.len()), Some(0));
    assert_ne!(out.status.code(), Some(0));
    // push-sweep reports the ceilings, growing with N, and the mode.
    let out = safegait(&[
        "push-sweep",
        "coman-push",
        "--json",
        "--directions",
        "backward",
        "--tolerance",
        "4",
        "--no-step-adjustment",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["step_adjustment"], false);
    let c = v["directions"]["backward"]["capture_ceiling_Ns"]
        .as_array()
        .expect("ceilings");
    let c: Vec<f64> = c.iter().map(|x| x.as_f64().expect("number")).collect();
    assert_eq!(c.len(), 3);
    assert!(c[0] > 0.0 && c[0] <= c[1] && c[1] <= c[2], "{c:?}");
    // coman-push offers shorter steps: the soonest-step ceiling is at least the scheduled
    // one for every N (an earlier touchdown only enlarges the viable region).
    let s = v["directions"]["backward"]["capture_ceiling_soonest_step_Ns"]
        .as_array()
        .expect("soonest-step ceilings");
    let s: Vec<f64> = s.iter().map(|x| x.as_f64().expect("number")).collect();
    assert_eq!(s.len(), 3);
    for (a, b) in s.iter().zip(&c) {
        assert!(a >= b, "{s:?} {c:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
