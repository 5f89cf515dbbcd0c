//! The C and C++ examples (`examples/c/`), compiled with the system `cc` and `c++` against
//! this crate's shared (C) and static (C++) library, print the same figures as the Rust API
//! computes here for the same calls, to 1e-12.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use safegait::demos::DemoSet;
use safegait::plan::{Plan, PlanError};
use safegait::prelude::*;

/// The workspace root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Where cargo put this crate's `libsafegait_c.{so,a}`: beside this test's executable.
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    let dir = exe.parent().expect("deps directory").to_path_buf();
    for lib in ["libsafegait_c.so", "libsafegait_c.a"] {
        assert!(
            dir.join(lib).exists(),
            "{lib} not in {} (cargo builds it with the tests)",
            dir.display()
        );
    }
    dir
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

/// `name value...` lines.
type Figures = BTreeMap<String, Vec<String>>;

fn parse(text: &str) -> Figures {
    let mut out = Figures::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        let Some(name) = words.next() else { continue };
        let values: Vec<String> = if name.ends_with(".active") {
            vec![line[name.len()..].trim().to_string()]
        } else {
            words.map(str::to_string).collect()
        };
        out.entry(name.to_string()).or_default().extend(values);
    }
    out
}

fn num(v: f64) -> String {
    format!("{v:e}")
}

/// What the examples print, from the Rust API.
fn rust_figures(demos: &Path) -> Figures {
    let mut f = Figures::new();
    let mut put = |name: &str, values: Vec<String>| {
        f.entry(name.to_string()).or_default().extend(values);
    };
    let robot = Robot::resolve("walker2").expect("robot");
    let (set, source) = DemoSet::load_dir_with_source(demos, Robot::resolve).expect("demos");
    let skill = Skill::builder(robot.clone())
        .demos(set)
        .source_robot(source)
        .learn()
        .expect("learn");
    let mut planner = skill.planner();
    let footholds = Task::Task2.footholds(&robot);
    let mut plan = planner.plan(&PlanRequest::new(footholds)).expect("plan");
    let report = |put: &mut dyn FnMut(&str, Vec<String>), prefix: &str, plan: &Plan| {
        let r = &plan.report;
        let k = |s: &str| format!("{prefix}.{s}");
        put(&k("verified"), vec![(r.verified as i32).to_string()]);
        put(&k("duration_s"), vec![num(plan.duration())]);
        put(
            &k("desired_point_error_max_m"),
            vec![num(r.desired_point_error_max_m)],
        );
        put(&k("violation_max_grid"), vec![num(r.violation_max_grid)]);
        put(&k("violation_max_dense"), vec![num(r.violation_max_dense)]);
        put(
            &k("dcm_error_max_m"),
            r.dcm_error_second_step_m.max.map(num).to_vec(),
        );
        put(
            &k("dcm_error_mean_m"),
            r.dcm_error_second_step_m.mean.map(num).to_vec(),
        );
        put(
            &k("final_velocity_mps"),
            r.final_velocity_mps.map(num).to_vec(),
        );
        put(
            &k("cop_outside_support_max_m"),
            vec![num(r.cop_outside_support_max_m)],
        );
        put(
            &k("qp"),
            [r.qp.variables, r.qp.rows, r.qp.active]
                .map(|v| v.to_string())
                .to_vec(),
        );
        put(&k("warnings"), vec![r.warnings.len().to_string()]);
        for l in &r.active_constraints {
            put(&k("active"), vec![l.to_string()]);
        }
    };
    report(&mut put, "task2", &plan);
    let steps = (plan.duration() * 1000.0).round() as usize;
    let (mut eta, mut sum) = ([0.0; 9], [0.0; 9]);
    for k in 0..=steps {
        plan.eval_into(k as f64 * 1e-3, &mut eta);
        for i in 0..9 {
            sum[i] += eta[i];
        }
    }
    put("eval.samples", vec![(steps + 1).to_string()]);
    put("eval.sum", sum.map(num).to_vec());
    put("eval.end", eta.map(num).to_vec());
    let mut state = plan.eval(0.0);
    state[3] += 0.005;
    state[4] -= 0.003;
    let replan = PlanRequest {
        initial_state: Some(state),
        ..PlanRequest::new(footholds)
    };
    planner.plan_into(&replan, &mut plan).expect("replan");
    report(&mut put, "replan", &plan);
    plan.eval_into(0.5, &mut eta);
    put("replan.eta_0.5", eta.map(num).to_vec());
    let mut far = footholds;
    far.next.x += 1.0;
    match planner.plan_into(&PlanRequest::new(far), &mut plan) {
        Err(PlanError::Infeasible(inf)) => {
            put("error.status", vec!["SG_ERROR_INFEASIBLE".into()]);
            let step = match inf.step {
                safegait::constraints::diagnose::Step::First => 1,
                safegait::constraints::diagnose::Step::Second => 2,
            };
            put("error.step", vec![step.to_string()]);
            put("error.family", vec![inf.family.name().to_string()]);
        }
        other => panic!("expected an infeasible request, got {other:?}"),
    }
    f
}

/// The largest difference between two sets of figures (numbers compared as numbers,
/// everything else exactly).
fn compare(name: &str, got: &Figures, want: &Figures) -> f64 {
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>(),
        "{name}: the figures printed"
    );
    let mut max: f64 = 0.0;
    for (key, w) in want {
        let g = &got[key];
        assert_eq!(g.len(), w.len(), "{name}: {key}");
        for (a, b) in g.iter().zip(w) {
            match (a.parse::<f64>(), b.parse::<f64>()) {
                (Ok(x), Ok(y)) if !key.ends_with(".active") => {
                    let d = (x - y).abs();
                    assert!(d <= 1e-12, "{name}: {key}: {x} vs {y}");
                    max = max.max(d);
                }
                _ => assert_eq!(a, b, "{name}: {key}"),
            }
        }
    }
    max
}

#[test]
fn the_c_and_cpp_examples_print_the_rust_figures() {
    let root = root();
    let include = Path::new(env!("CARGO_MANIFEST_DIR")).join("include");
    let examples = root.join("examples/c");
    let demos = root.join("crates/safegait/data/walker2");
    let libs = library_dir();
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let c_exe = out.join("plan_task2_c");
    let cpp_exe = out.join("plan_task2_cpp");
    // C against the shared library, C++ against the static one.
    run(Command::new("cc")
        .args(["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(&include)
        .arg(examples.join("plan_task2.c"))
        .arg("-L")
        .arg(&libs)
        .arg(format!("-Wl,-rpath,{}", libs.display()))
        .args(["-lsafegait_c", "-lm", "-o"])
        .arg(&c_exe));
    run(Command::new("c++")
        .args(["-std=c++17", "-O2", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(&include)
        .arg("-I")
        .arg(&examples)
        .arg(examples.join("plan_task2.cpp"))
        .arg(libs.join("libsafegait_c.a"))
        .args(["-lpthread", "-ldl", "-lm", "-lrt", "-lutil", "-o"])
        .arg(&cpp_exe));
    let want = rust_figures(&demos);
    assert_eq!(want["task2.verified"], ["1"]);
    assert_eq!(want["replan.verified"], ["1"]);
    let c = parse(&run(Command::new(&c_exe).arg(&demos)));
    let cpp = parse(&run(Command::new(&cpp_exe).arg(&demos)));
    let dc = compare("C", &c, &want);
    let dcpp = compare("C++", &cpp, &want);
    eprintln!(
        "C example vs Rust: max difference {dc:e} over {} figures; C++: {dcpp:e}",
        want.values().map(Vec::len).sum::<usize>()
    );
}
