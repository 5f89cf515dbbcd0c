//! `safegait bench --json`: the control-loop series (replans into one plan) reports its
//! latency percentiles and 0 heap allocations per warm replan; the existing keys stay.

use std::process::Command;

#[test]
fn bench_reports_the_control_loop_and_no_allocations() {
    let out = Command::new(env!("CARGO_BIN_EXE_safegait"))
        .args([
            "bench",
            "--json",
            "--no-scaling",
            "--replans",
            "20",
            "--loop-replans",
            "60",
            "--learns",
            "1",
            "--straightforward",
            "1",
        ])
        .output()
        .expect("run safegait");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in [
        "machine",
        "replan_ms",
        "learn_ms",
        "learn_stages_ms",
        "straightforward",
        "skill_bytes",
        "series",
        "scaling",
        "growth_exponents",
        "control_loop",
        "allocations_per_replan",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    let l = &v["control_loop"];
    assert_eq!(l["replans"], 60);
    assert_eq!(l["failures"], 0);
    for q in ["median", "p99", "p999", "max"] {
        assert!(l["replan_ms"][q].as_f64().is_some_and(|x| x > 0.0), "{q}");
    }
    assert_eq!(v["allocations_per_replan"], 0.0);
    assert_eq!(l["allocations_max"], 0);
    assert!(l["allocations_first"].as_u64().is_some_and(|n| n > 0));
    // The push-replan series: the QP of each replan as counts (a plan solved from a cold
    // start needs at least one iteration per row it activates, and rows to activate).
    let p = &v["push_replan"];
    assert!(p["requests"].as_u64().is_some_and(|n| n > 0), "{p}");
    for key in [
        "fixed_qp_iterations_median",
        "adjusted_qp_iterations_median",
        "fixed_rows_median",
        "adjusted_rows_median",
    ] {
        assert!(p[key].as_f64().is_some_and(|x| x >= 1.0), "{key}: {p}");
    }
}
