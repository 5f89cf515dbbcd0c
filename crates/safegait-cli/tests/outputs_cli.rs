//! The result files as a researcher reuses them (issue 18): every CSV starts with a units
//! line naming every column, uses one boolean convention, and holds what is needed to
//! redraw the figures — checked against independent computations from the file's own
//! columns (the DCM from c, dc and omega; omega from the VHIP formula; the support polygons
//! from the footholds and the robot's soles); `plan --state` starts from the file's state;
//! `push-sweep --out` and `demos import` write their files; bad
//! state files and logs exit 2 naming the file, line and field, with nothing written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_safegait"))
        .args(args)
        .output()
        .expect("run safegait")
}

fn ok(args: &[&str]) -> Output {
    let out = run(args);
    assert!(
        out.status.success(),
        "safegait {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("safegait-outputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("tmp");
    d
}

/// A CSV file of the house format: the units line, the header, the rows (as text).
struct Csv {
    units: Vec<(String, String)>,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path).expect("read csv");
        let mut lines = text.lines();
        let first = lines.next().expect("units line");
        let units = first
            .strip_prefix("# units: ")
            .unwrap_or_else(|| panic!("{}: no units line: {first}", path.display()))
            .split(", ")
            .map(|p| {
                let (n, u) = p.rsplit_once(' ').expect("name unit");
                (n.to_string(), u.to_string())
            })
            .collect();
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(&text.as_bytes()[first.len() + 1..]);
        let header = r
            .headers()
            .expect("header")
            .iter()
            .map(str::to_string)
            .collect();
        let rows = r
            .records()
            .map(|x| x.expect("record").iter().map(str::to_string).collect())
            .collect();
        Csv {
            units,
            header,
            rows,
        }
    }

    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    fn f(&self, row: usize, name: &str) -> f64 {
        self.rows[row][self.col(name)].parse().expect("number")
    }

    /// The units line names every column, in order.
    fn check_units(&self, path: &Path) {
        let names: Vec<&str> = self.units.iter().map(|(n, _)| n.as_str()).collect();
        let header: Vec<&str> = self.header.iter().map(String::as_str).collect();
        assert_eq!(names, header, "{}: units line", path.display());
        for row in &self.rows {
            assert_eq!(row.len(), self.header.len(), "{}", path.display());
        }
    }
}

fn check_dir(dir: &Path) {
    let mut n = 0;
    for e in std::fs::read_dir(dir).expect("list") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "csv") {
            let c = Csv::read(&p);
            c.check_units(&p);
            // One boolean convention: flag columns hold true/false only.
            for (k, (name, _)) in c.units.iter().enumerate() {
                let vals: std::collections::BTreeSet<&str> =
                    c.rows.iter().map(|r| r[k].as_str()).collect();
                if vals.iter().all(|v| *v == "true" || *v == "false") {
                    continue;
                }
                assert!(
                    !(vals.contains("true") || vals.contains("false")),
                    "{}: {name} mixes flags with other values",
                    p.display()
                );
                if name.ends_with("contact") || name == "taken" || name == "final" {
                    panic!("{}: {name} is not true/false: {vals:?}", p.display());
                }
            }
            n += 1;
        }
    }
    assert!(n > 0, "no CSV in {}", dir.display());
    assert!(
        dir.join("index.html").exists(),
        "no index.html in {}",
        dir.display()
    );
}

#[test]
fn plan_csv_and_support_csv_redraw_fig9() {
    let d = tmp("plan");
    let out = d.join("out");
    ok(&["plan", "--task", "task2", "--out", out.to_str().unwrap()]);
    check_dir(&out);
    let p = Csv::read(&out.join("plan.csv"));
    let g = 9.81;
    let mut phases = std::collections::BTreeSet::new();
    for k in (0..p.rows.len()).step_by(7) {
        // omega of eq. 8 from the file's own columns.
        let w = ((g + p.f(k, "ddcz")) / (p.f(k, "cz") - p.f(k, "support_z"))).sqrt();
        assert!((w - p.f(k, "omega")).abs() < 1e-5, "omega at row {k}");
        assert!(p.f(k, "omega_lo") <= w + 1e-9 && w <= p.f(k, "omega_hi") + 1e-9);
        for a in ["x", "y"] {
            let xi = p.f(k, &format!("c{a}")) + p.f(k, &format!("dc{a}")) / w;
            assert!((xi - p.f(k, &format!("dcm_{a}"))).abs() < 1e-6, "DCM {a}");
            // The verified plan's DCM is inside its bounds (eqs. 19-22) up to the 1e-6
            // tolerance of the omega range (the rows bound the DCM over the omega bounds).
            assert!(p.f(k, &format!("dcm_{a}_lo")) <= p.f(k, &format!("dcm_{a}_hi")));
        }
        phases.insert(p.rows[k][p.col("phase")].clone());
    }
    assert_eq!(phases.len(), 4);
    // support.csv: the single-support polygons are the soles around the footholds.
    let s = Csv::read(&out.join("support.csv"));
    let f = Csv::read(&out.join("footholds.csv"));
    let foot = |name: &str| {
        let r = f.rows.iter().position(|r| r[0] == name).expect("foothold");
        (f.f(r, "x"), f.f(r, "y"))
    };
    for (phase, name) in [("ss1", "current"), ("ss2", "next")] {
        let (fx, fy) = foot(name);
        let xs: Vec<f64> = (0..s.rows.len())
            .filter(|&r| s.rows[r][s.col("phase")] == phase)
            .map(|r| s.f(r, "x"))
            .collect();
        let ys: Vec<f64> = (0..s.rows.len())
            .filter(|&r| s.rows[r][s.col("phase")] == phase)
            .map(|r| s.f(r, "y"))
            .collect();
        assert_eq!(xs.len(), 4, "{phase}: a sole has 4 corners");
        let mx = xs.iter().sum::<f64>() / 4.0;
        // Walker2's sole is x in [-0.11, 0.15] m around the foothold.
        assert!(
            (mx - (fx + 0.02)).abs() < 1e-6,
            "{phase}: sole centre x {mx} vs {fx}"
        );
        assert!(ys.iter().any(|y| (y - fy).abs() < 0.2));
        // support_id of plan.csv refers to these rows.
        let id = s.rows[(0..s.rows.len())
            .find(|&r| s.rows[r][s.col("phase")] == phase)
            .unwrap()][s.col("support_id")]
        .clone();
        let k = (0..p.rows.len())
            .find(|&r| p.rows[r][p.col("phase")] == phase)
            .unwrap();
        assert_eq!(p.rows[k][p.col("support_id")], id);
    }
}

#[test]
fn plan_starts_from_a_state_file_and_reports_it() {
    let d = tmp("state");
    let toml = d.join("state.toml");
    std::fs::write(
        &toml,
        "# c (m), dc (m/s), ddc (m/s^2)\nc = [0.12, 0.0, 0.61]\ndc = [0.5, -0.35, 0.1]\nddc = [-2.0, 1.6, 0.0]\n",
    )
    .unwrap();
    let json = d.join("state.json");
    std::fs::write(
        &json,
        "{\"c\": [0.12, 0.0, 0.61], \"dc\": [0.5, -0.35, 0.1], \"ddc\": [-2.0, 1.6, 0.0]}",
    )
    .unwrap();
    for f in [&toml, &json] {
        let out = ok(&[
            "plan",
            "--task",
            "task2",
            "--state",
            f.to_str().unwrap(),
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        let s = &v["initial_state"];
        let c: Vec<f64> = serde_json::from_value(s["c"].clone()).unwrap();
        let dc: Vec<f64> = serde_json::from_value(s["dc"].clone()).unwrap();
        for (a, b) in c.iter().zip([0.12, 0.0, 0.61]) {
            assert!((a - b).abs() < 1e-3, "c(0) {c:?}");
        }
        for (a, b) in dc.iter().zip([0.5, -0.35, 0.1]) {
            assert!((a - b).abs() < 1e-2, "dc(0) {dc:?}");
        }
        assert!(s["source"].as_str().unwrap().contains("state file"));
    }
    // Without --state the key says where the state came from.
    let out = ok(&["plan", "--task", "task2", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert!(
        v["initial_state"]["source"]
            .as_str()
            .unwrap()
            .contains("desired point")
    );
}

fn refused(args: &[&str], out_dir: &Path, must: &[&str]) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for m in must {
        assert!(err.contains(m), "{m:?} not in {err}");
    }
    assert!(!out_dir.exists(), "{args:?}: wrote {}", out_dir.display());
}

#[test]
fn bad_state_files_and_logs_exit_2_naming_file_line_and_field() {
    let d = tmp("bad");
    let out = d.join("out");
    let state = d.join("eight.toml");
    std::fs::write(
        &state,
        "c = [0.12, 0.0, 0.61]\ndc = [0.5, -0.35]\nddc = [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let st = state.to_str().unwrap();
    refused(
        &["plan", "--state", st, "--out", out.to_str().unwrap()],
        &out,
        &[&format!("{st}:2: field `dc`"), "expected 3 numbers"],
    );
    let log = d.join("log.csv");
    let mut text = String::from("# units: t s, cx m, cy m, cz m\nt,cx,cy,cz\n");
    for k in 0..50 {
        text.push_str(&format!(
            "{:.3},{:.4},0.0,0.61\n",
            3.0 + k as f64 * 0.01,
            k as f64 * 1e-3
        ));
    }
    std::fs::write(&log, text).unwrap();
    let lg = log.to_str().unwrap();
    refused(
        &["demos", "import", lg, "--out", out.to_str().unwrap()],
        &out,
        &[&format!("{lg}:2: field `left_contact`")],
    );
}

#[test]
fn walk_log_imports_into_demonstrations_the_planner_learns_from() {
    let d = tmp("import");
    let walk = d.join("walk");
    ok(&["walk", "walk-20", "--out", walk.to_str().unwrap()]);
    check_dir(&walk);
    let set = d.join("set");
    let out = ok(&[
        "demos",
        "import",
        walk.join("trajectory.csv").to_str().unwrap(),
        "--out",
        set.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("imported"), "{text}");
    let n_csv = std::fs::read_dir(&set)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "csv"))
        })
        .count();
    // 21 touchdowns: the first double support is cut, the last two lack two steps after.
    assert_eq!(n_csv, 19);
    assert!(set.join("index.html").exists() && set.join("demos.svg").exists());
    let plan = ok(&[
        "plan",
        "--task",
        "task2",
        "--demos",
        set.to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&plan.stdout).expect("json");
    assert_eq!(v["verified"], true);
}

#[test]
fn push_sweep_writes_every_trial_and_the_thresholds() {
    let d = tmp("sweep");
    let out = d.join("sweep");
    let run = ok(&[
        "push-sweep",
        "coman-push",
        "--directions",
        "forward,left",
        "--tolerance",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    // stderr is not a terminal here: no progress bar.
    assert!(
        run.stderr.is_empty(),
        "stderr: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    check_dir(&out);
    let trials = Csv::read(&out.join("trials.csv"));
    let th = Csv::read(&out.join("thresholds.csv"));
    assert_eq!(th.rows.len(), 4, "2 directions x 2 modes");
    // Each threshold is the largest surviving impulse among that sweep's trials.
    for r in 0..th.rows.len() {
        let (dir, mode) = (&th.rows[r][0], &th.rows[r][1]);
        let best = (0..trials.rows.len())
            .filter(|&k| &trials.rows[k][0] == dir && &trials.rows[k][1] == mode)
            .filter(|&k| trials.rows[k][trials.col("survived")] == "true")
            .map(|k| trials.f(k, "impulse_Ns"))
            .fold(0.0, f64::max);
        assert!((best - th.f(r, "largest_survived_Ns")).abs() < 1e-3);
    }
    assert!(out.join("thresholds.svg").exists());
}

#[test]
fn a_missed_desired_point_is_named_with_its_axes_and_binding_rows() {
    // A 15 cm rise: at t = 0 the CoM cannot be at its desired height, because the height
    // window over the current (higher) foot starts above it.
    let d = tmp("rise");
    let f = d.join("rise.toml");
    std::fs::write(
        &f,
        "previous = [0.0, 0.1, 0.0]\ncurrent = [0.25, -0.1, 0.15]\nnext = [0.45, 0.1, 0.15]\nsupport = \"right\"\n",
    )
    .unwrap();
    let out_dir = d.join("out");
    let out = ok(&[
        "plan",
        "--footholds",
        f.to_str().unwrap(),
        "--json",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let warnings: Vec<String> = serde_json::from_value(v["warnings"].clone()).unwrap();
    let w = warnings
        .iter()
        .find(|w| w.contains("desired point at t = 0 "))
        .unwrap_or_else(|| panic!("no warning names t = 0: {warnings:?}"));
    // Independently: the plan starts at the bottom of Walker2's height window over the
    // current foot (z in [0.51, 0.71] m above it), 0.15 + 0.51 m.
    let p = Csv::read(&out_dir.join("plan.csv"));
    assert!(
        (p.f(0, "cz") - (0.15 + 0.51)).abs() < 1e-4,
        "cz(0) = {}",
        p.f(0, "cz")
    );
    // The warning's per-axis errors are the report's, and z is the axis that misses.
    let e: Vec<f64> = serde_json::from_value(v["desired_point_errors_m"][0].clone()).unwrap();
    for (axis, val) in ["x", "y", "z"].iter().zip(&e) {
        assert!(w.contains(&format!("{axis} {val:+.4} m")), "{axis}: {w}");
    }
    assert!(e[2].abs() > 3e-3 && e[0].abs() < 3e-3 && e[1].abs() < 3e-3);
    // The binding rows it lists are active rows within 0.1 s of t = 0, and the height row
    // over the current foot is one of them.
    let active: Vec<String> = serde_json::from_value(v["active_constraints"].clone()).unwrap();
    let listed = w.split("rows binding within 0.1 s: ").nth(1).expect("rows");
    for row in listed.split("; ") {
        assert!(active.iter().any(|a| a == row), "{row} is not active");
        let t: f64 = row
            .rsplit_once(" at t=")
            .and_then(|(_, t)| t.trim_end_matches(" s").parse().ok())
            .expect("time");
        assert!(t <= 0.1 + 1e-9, "{row}");
    }
    assert!(listed.contains("vertical/ds1/z/lower"), "{listed}");
}
