//! Hardening (issue 6): every input file validated with located messages, infeasible
//! requests refused with a typed error that names step, phase, time and constraint family,
//! property tests on random requests inside and outside the robot's limits (checked
//! independently, `common/`), numerical robustness of learning, and the table of bad-input
//! messages in `docs/bad-input.md` (generated here: `SAFEGAIT_BLESS=1` rewrites it).

mod common;

use std::path::{Path, PathBuf};
use std::sync::{Arc, LazyLock};

use nalgebra::Vector3;
use proptest::prelude::*;
use safegait::constraints::diagnose::{ConstraintFamily, Infeasibility, Source, Step};
use safegait::constraints::{Family, Phase};
use safegait::demos::{DemoSet, Demonstration, default_walker2_set};
use safegait::learn::skill::{Formulation, LearnConfig, Skill};
use safegait::model::state::Eta;
use safegait::plan::{Plan, PlanError, PlanRequest, PlannerSettings};
use safegait::util::rng::Rng;
use safegait::{Error, Footholds, InputError, LearnError, Robot, Side, Task};

use common::{speed_at_end, violation, worst_between_grid};

static ROBOT: LazyLock<Robot> = LazyLock::new(Robot::walker2);
static SET: LazyLock<DemoSet> =
    LazyLock::new(|| default_walker2_set().expect("shipped demonstrations"));
static SKILL: LazyLock<Arc<Skill>> = LazyLock::new(|| {
    Skill::builder(ROBOT.clone())
        .demos(SET.clone())
        .learn()
        .expect("learn")
});

const WALKER2_TOML: &str = include_str!("../robots/walker2.toml");
const DEMO_1: &str = include_str!("../data/walker2/demo_1.csv");
const DEMO_2: &str = include_str!("../data/walker2/demo_2.csv");
const FOOTHOLDS: &str = "previous = [0.0, 0.1, 0.0]\ncurrent = [0.25, -0.1, 0.07]\nnext = [0.45, 0.1, 0.0]\nsupport = \"right\"\n";

/// `text` with `from` replaced by `to`; panics if `from` is not there (the base changed).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} not in the base text");
    text.replacen(from, to, 1)
}

// ---------------------------------------------------------------------------------------
// Bad input: each case, its message, and the table in docs/bad-input.md.

/// One bad-input case: what it is, and the error it produced.
struct Case {
    group: &'static str,
    what: &'static str,
    message: String,
    /// True if the message must carry a line number (file formats with lines).
    needs_line: bool,
    /// The file the error must name, if any.
    file: Option<&'static str>,
    /// The field the error must name, if any.
    field: Option<&'static str>,
    /// The CLI's exit code for this case.
    exit: u8,
}

fn input_case(
    group: &'static str,
    what: &'static str,
    file: Option<&'static str>,
    field: Option<&'static str>,
    needs_line: bool,
    r: Result<impl std::fmt::Debug, InputError>,
) -> Case {
    let e = match r {
        Ok(v) => panic!("{group}: {what}: accepted: {v:?}"),
        Err(e) => e,
    };
    if needs_line {
        assert!(e.line.is_some(), "{group}: {what}: no line in {e}");
    }
    if let Some(f) = file {
        assert_eq!(
            e.file.as_deref(),
            Some(Path::new(f)),
            "{group}: {what}: {e}"
        );
    }
    if let Some(f) = field {
        assert_eq!(e.field.as_deref(), Some(f), "{group}: {what}: {e}");
    }
    assert!(!e.message.trim().is_empty());
    Case {
        group,
        what,
        message: e.to_string(),
        needs_line,
        file,
        field,
        exit: 2,
    }
}

fn robot(text: &str) -> Result<Robot, InputError> {
    Robot::from_toml_str(text, Some(Path::new("robot.toml")))
}

fn footholds(text: &str) -> Result<Footholds, InputError> {
    Footholds::from_toml_str(text, Some(Path::new("footholds.toml")))
}

/// Load a set from in-memory files labelled `demos/...`, with the source robot resolved and
/// the step time checked, as `safegait plan --demos demos` does.
fn demo_set(manifest: &str, files: &[(&str, String)]) -> Result<(DemoSet, Robot), InputError> {
    let dir = Path::new("demos");
    DemoSet::from_manifest_text_with_source(
        manifest,
        &dir.join("manifest.toml"),
        |name| {
            let path = dir.join(name);
            files
                .iter()
                .find(|(f, _)| *f == name)
                .map(|(_, t)| (path.clone(), t.clone()))
                .ok_or_else(|| {
                    InputError::new("cannot read: No such file or directory (os error 2)")
                        .in_file(&path)
                })
        },
        Robot::resolve,
    )
}

fn two_files() -> Vec<(&'static str, String)> {
    vec![
        ("demo_1.csv", DEMO_1.to_string()),
        ("demo_2.csv", DEMO_2.to_string()),
    ]
}

const TWO: &str = "robot = \"walker2\"\nstep_time_s = 0.7\nsupport = \"right\"\nfiles = [\"demo_1.csv\", \"demo_2.csv\"]\n";

/// demo_1 with data line `k` (0-based among data rows) replaced by `f(line)`.
fn demo_with_row(k: usize, f: impl Fn(&str) -> String) -> String {
    let mut out = String::new();
    let mut row = 0;
    let mut header_seen = false;
    for line in DEMO_1.lines() {
        if line.starts_with('#') {
            out.push_str(line);
        } else if !header_seen {
            header_seen = true;
            out.push_str(line);
        } else {
            if row == k {
                out.push_str(&f(line));
            } else {
                out.push_str(line);
            }
            row += 1;
        }
        out.push('\n');
    }
    out
}

fn with_demo_1(text: String) -> Result<(DemoSet, Robot), InputError> {
    demo_set(
        TWO,
        &[("demo_1.csv", text), ("demo_2.csv", DEMO_2.to_string())],
    )
}

fn infeasible_case(group: &'static str, what: &'static str, r: Result<Plan, PlanError>) -> Case {
    let msg = match r {
        Ok(p) => panic!("{what}: planned: {:?}", p.report),
        Err(e @ PlanError::Infeasible(_)) => e.to_string(),
        Err(e) => panic!("{what}: expected Infeasible, got {e}"),
    };
    Case {
        group,
        what,
        message: msg,
        needs_line: false,
        file: None,
        field: None,
        exit: 2,
    }
}

fn learn_case(group: &'static str, what: &'static str, r: Result<Skill, LearnError>) -> Case {
    let msg = match r {
        Ok(_) => panic!("{what}: learned"),
        Err(e) => Error::from(e).to_string(),
    };
    Case {
        group,
        what,
        message: msg,
        needs_line: false,
        file: None,
        field: None,
        exit: 2,
    }
}

fn far_state(f: &Footholds) -> Eta {
    let mut s = Eta::zeros();
    s[0] = (f.previous.x + f.current.x) / 2.0;
    s[1] = (f.previous.y + f.current.y) / 2.0;
    s[2] = f.current.z + ROBOT.nominal_com_height_m;
    s[4] = -2.5;
    s
}

/// Every documented bad-input case with the message it produces.
fn cases() -> Vec<Case> {
    let mut c = Vec::new();
    let r = "robot TOML";
    let rf = Some("robot.toml");
    let w = WALKER2_TOML;
    c.push(input_case(r, "empty file", rf, None, false, robot("")));
    c.push(input_case(
        r,
        "TOML syntax error",
        rf,
        None,
        true,
        robot(&edit(w, "step_time_s = 0.7", "step_time_s 0.7")),
    ));
    c.push(input_case(
        r,
        "unknown key",
        rf,
        None,
        true,
        robot(&edit(w, "[foot] ", "[foot]\nheel_m = 0.1\n")),
    ));
    c.push(input_case(
        r,
        "missing key",
        rf,
        None,
        true,
        robot(&edit(w, "step_time_s = 0.7 ", "# ")),
    ));
    c.push(input_case(
        r,
        "duplicate key",
        rf,
        None,
        true,
        robot(&edit(
            w,
            "x_min_m = -0.11",
            "x_min_m = -0.11\nx_min_m = -0.12",
        )),
    ));
    c.push(input_case(
        r,
        "wrong type",
        rf,
        None,
        true,
        robot(&edit(w, "step_time_s = 0.7", "step_time_s = \"fast\"")),
    ));
    c.push(input_case(
        r,
        "NaN",
        rf,
        Some("friction_coefficient"),
        true,
        robot(&edit(
            w,
            "friction_coefficient = 0.6",
            "friction_coefficient = nan",
        )),
    ));
    c.push(input_case(
        r,
        "infinity",
        rf,
        Some("gravity_mps2"),
        true,
        robot(&edit(w, "gravity_mps2 = 9.81", "gravity_mps2 = inf")),
    ));
    c.push(input_case(
        r,
        "non-positive step time (outside [0.4, 1.2] s)",
        rf,
        Some("gait.step_time_s"),
        true,
        robot(&edit(w, "step_time_s = 0.7", "step_time_s = 0.0")),
    ));
    c.push(input_case(
        r,
        "step time far beyond its range (1e300 s)",
        rf,
        Some("gait.step_time_s"),
        true,
        robot(&edit(w, "step_time_s = 0.7", "step_time_s = 1e300")),
    ));
    c.push(input_case(
        r,
        "a length beyond its range",
        rf,
        Some("foot.x_max_m"),
        true,
        robot(&edit(w, "x_max_m = 0.15", "x_max_m = 1e9")),
    ));
    c.push(input_case(
        r,
        "double-support ratio outside [0.1, 0.6]",
        rf,
        Some("gait.double_support_ratio"),
        true,
        robot(&edit(
            w,
            "double_support_ratio = 0.2",
            "double_support_ratio = 1.0",
        )),
    ));
    c.push(input_case(
        r,
        "unordered bounds",
        rf,
        Some("step_limits.length_max_m"),
        true,
        robot(&edit(w, "length_max_m = 0.35", "length_max_m = -0.2")),
    ));
    c.push(input_case(
        r,
        "feet may cross (width_min <= 0)",
        rf,
        Some("step_limits.width_min_m"),
        true,
        robot(&edit(w, "width_min_m = 0.18", "width_min_m = -0.05")),
    ));
    c.push(input_case(
        r,
        "sole does not contain its centre",
        rf,
        Some("foot.x_min_m"),
        true,
        robot(&edit(w, "x_min_m = -0.11", "x_min_m = 0.02")),
    ));
    c.push(input_case(
        r,
        "rise limit beyond the height range",
        rf,
        Some("step_limits.max_rise_m"),
        true,
        robot(&edit(w, "max_rise_m = 0.2 ", "max_rise_m = 0.3 ")),
    ));
    c.push(input_case(
        r,
        "nominal step width outside the limits",
        rf,
        Some("gait.nominal_step_width_m"),
        true,
        robot(&edit(
            w,
            "nominal_step_width_m = 0.2",
            "nominal_step_width_m = 0.4",
        )),
    ));
    c.push(input_case(
        r,
        "nominal height outside the height bounds",
        rf,
        Some("gait.nominal_com_height_m"),
        true,
        robot(&edit(
            w,
            "nominal_com_height_m = 0.61",
            "nominal_com_height_m = 0.9",
        )),
    ));
    c.push(input_case(
        r,
        "omega_0 = sqrt(g/z_c) outside the omega bounds",
        rf,
        Some("omega.min_per_s"),
        true,
        robot(&edit(w, "min_per_s = 3.4", "min_per_s = 4.5")),
    ));
    c.push(input_case(
        r,
        "unknown robot name (--robot)",
        None,
        Some("robot"),
        false,
        Robot::resolve("atlas"),
    ));

    let f = "footholds TOML";
    let ff = Some("footholds.toml");
    c.push(input_case(
        f,
        "missing key",
        ff,
        None,
        false,
        footholds(&edit(FOOTHOLDS, "next = [0.45, 0.1, 0.0]\n", "")),
    ));
    c.push(input_case(
        f,
        "two coordinates instead of three",
        ff,
        None,
        true,
        footholds(&edit(FOOTHOLDS, "[0.25, -0.1, 0.07]", "[0.25, -0.1]")),
    ));
    c.push(input_case(
        f,
        "five numbers instead of [x, y, z] or [x, y, z, yaw]",
        ff,
        None,
        true,
        footholds(&edit(
            FOOTHOLDS,
            "[0.25, -0.1, 0.07]",
            "[0.25, -0.1, 0.07, 0.3, 1.0]",
        )),
    ));
    c.push(input_case(
        f,
        "a fourth element that is a string",
        ff,
        Some("current"),
        true,
        footholds(&edit(
            FOOTHOLDS,
            "[0.25, -0.1, 0.07]",
            "[0.25, -0.1, 0.07, \"yaw\"]",
        )),
    ));
    c.push(input_case(
        f,
        "a coordinate beyond its range",
        ff,
        Some("next"),
        true,
        footholds(&edit(FOOTHOLDS, "0.45", "1e300")),
    ));
    c.push(input_case(
        f,
        "a coordinate that is not a number",
        ff,
        None,
        true,
        footholds(&edit(FOOTHOLDS, "0.45", "\"x\"")),
    ));
    c.push(input_case(
        f,
        "NaN coordinate",
        ff,
        Some("current"),
        true,
        footholds(&edit(FOOTHOLDS, "0.07", "nan")),
    ));
    c.push(input_case(
        f,
        "infinite coordinate",
        ff,
        Some("next"),
        true,
        footholds(&edit(FOOTHOLDS, "0.45", "-inf")),
    ));
    c.push(input_case(
        f,
        "unknown support side",
        ff,
        None,
        true,
        footholds(&edit(FOOTHOLDS, "\"right\"", "\"up\"")),
    ));
    c.push(input_case(
        f,
        "unknown key",
        ff,
        None,
        true,
        footholds(&format!("{FOOTHOLDS}yaw = 0.1\n")),
    ));

    let d = "demonstration CSV";
    let d1 = Some("demos/demo_1.csv");
    c.push(input_case(
        d,
        "empty file",
        d1,
        None,
        false,
        with_demo_1(String::new()),
    ));
    c.push(input_case(
        d,
        "header only (empty time column)",
        d1,
        None,
        false,
        with_demo_1("t,cx,cy,cz\n".into()),
    ));
    c.push(input_case(
        d,
        "unknown column",
        d1,
        Some("speed"),
        true,
        with_demo_1(edit(DEMO_1, "t,cx,cy,cz,", "t,speed,cy,cz,")),
    ));
    c.push(input_case(
        d,
        "missing column",
        d1,
        Some("ddcz"),
        true,
        with_demo_1(edit(DEMO_1, ",ddcy,ddcz", ",ddcy")),
    ));
    c.push(input_case(
        d,
        "NaN value",
        d1,
        Some("cy"),
        true,
        with_demo_1(demo_with_row(5, |l| {
            let mut v: Vec<&str> = l.split(',').collect();
            v[2] = "NaN";
            v.join(",")
        })),
    ));
    c.push(input_case(
        d,
        "infinite value",
        d1,
        Some("ddcz"),
        true,
        with_demo_1(demo_with_row(7, |l| {
            let mut v: Vec<&str> = l.split(',').collect();
            v[9] = "inf";
            v.join(",")
        })),
    ));
    c.push(input_case(
        d,
        "a value that is not a number",
        d1,
        Some("cz"),
        true,
        with_demo_1(demo_with_row(3, |l| {
            let mut v: Vec<&str> = l.split(',').collect();
            v[3] = "0.6m";
            v.join(",")
        })),
    ));
    c.push(input_case(
        d,
        "too few fields",
        d1,
        Some("ddcz"),
        true,
        with_demo_1(demo_with_row(2, |l| {
            let v: Vec<&str> = l.split(',').collect();
            v[..9].join(",")
        })),
    ));
    c.push(input_case(
        d,
        "non-monotonic time",
        d1,
        Some("t"),
        true,
        with_demo_1(demo_with_row(10, |l| {
            let mut v: Vec<&str> = l.split(',').collect();
            v[0] = "0.01";
            v.join(",")
        })),
    ));
    c.push(input_case(
        d,
        "time not starting at 0",
        d1,
        Some("t"),
        true,
        with_demo_1({
            let mut lines: Vec<String> = DEMO_1.lines().map(String::from).collect();
            // Drop the first 20 samples (after 2 comment lines and the header).
            lines.drain(3..23);
            lines.join("\n") + "\n"
        }),
    ));
    c.push(input_case(
        d,
        "time not ending at 2T",
        d1,
        Some("t"),
        true,
        with_demo_1({
            let lines: Vec<&str> = DEMO_1.lines().collect();
            lines[..lines.len() - 20].join("\n") + "\n"
        }),
    ));
    c.push(input_case(
        d,
        "fewer than 10 samples",
        d1,
        None,
        true,
        with_demo_1({
            let lines: Vec<&str> = DEMO_1.lines().collect();
            lines[..8].join("\n") + "\n"
        }),
    ));

    c.push(input_case(
        d,
        "a value beyond its range",
        d1,
        Some("cx"),
        true,
        with_demo_1(demo_with_row(20, |l| {
            let mut f: Vec<String> = l.split(',').map(str::to_string).collect();
            f[1] = "1e300".into();
            f.join(",")
        })),
    ));

    let m = "demonstration manifest";
    let mf = Some("demos/manifest.toml");
    c.push(input_case(
        m,
        "fewer than 2 demonstrations",
        mf,
        Some("files"),
        true,
        demo_set(
            &edit(TWO, ", \"demo_2.csv\"", ""),
            &[("demo_1.csv", DEMO_1.to_string())],
        ),
    ));
    c.push(input_case(
        m,
        "step time disagrees with the robot's",
        mf,
        Some("step_time_s"),
        true,
        demo_set(
            &edit(TWO, "step_time_s = 0.7", "step_time_s = 0.8"),
            &[
                ("demo_1.csv", stretch_time(DEMO_1, 0.8 / 0.7)),
                ("demo_2.csv", stretch_time(DEMO_2, 0.8 / 0.7)),
            ],
        ),
    ));
    c.push(input_case(
        m,
        "step time not a positive number",
        mf,
        Some("step_time_s"),
        true,
        demo_set(
            &edit(TWO, "step_time_s = 0.7", "step_time_s = nan"),
            &two_files(),
        ),
    ));
    c.push(input_case(
        m,
        "unknown key",
        mf,
        None,
        true,
        demo_set(&format!("{TWO}weights = [1, 2]\n"), &two_files()),
    ));
    c.push(input_case(
        m,
        "unknown source robot",
        mf,
        Some("robot"),
        true,
        demo_set(&edit(TWO, "\"walker2\"", "\"atlas\""), &two_files()),
    ));
    c.push(input_case(
        m,
        "a file outside the set's directory",
        mf,
        Some("files"),
        true,
        demo_set(
            &edit(TWO, "\"demo_2.csv\"", "\"../demo_2.csv\""),
            &two_files(),
        ),
    ));
    c.push(input_case(
        m,
        "a listed file that does not exist",
        Some("demos/demo_3.csv"),
        None,
        false,
        demo_set(&edit(TWO, "\"demo_2.csv\"", "\"demo_3.csv\""), &two_files()),
    ));

    let p = "infeasible request";
    let base = Task::Task1.footholds(&ROBOT);
    let mut long = base;
    long.next.x = base.current.x + 0.5;
    c.push(infeasible_case(
        p,
        "step longer than the reach",
        SKILL.plan(&PlanRequest::new(long)),
    ));
    let mut wide = base;
    wide.next.y = base.current.y + 0.45;
    c.push(infeasible_case(
        p,
        "step wider than the reach",
        SKILL.plan(&PlanRequest::new(wide)),
    ));
    let mut cross = base;
    cross.next.y = base.current.y - 0.05;
    c.push(infeasible_case(
        p,
        "crossing feet",
        SKILL.plan(&PlanRequest::new(cross)),
    ));
    let mut rise = base;
    rise.next.z = 0.25;
    c.push(infeasible_case(
        p,
        "rise beyond the vertical limits",
        SKILL.plan(&PlanRequest::new(rise)),
    ));
    // Issue 20, item 5: a rise exactly at the limit (the height range) leaves a zero-width
    // height window over both feet; the reach check refuses it naming the rise, rather
    // than the QP with a list of conflicting rows.
    for (what, dz) in [
        ("rise exactly at max_rise_m", 0.0),
        ("rise 2 micrometres below max_rise_m", -2e-6),
    ] {
        let mut at = Task::Task1.footholds(&ROBOT);
        at.next.z = at.current.z + ROBOT.max_step_rise_m + dz;
        let r = SKILL.plan(&PlanRequest::new(at));
        if let Err(PlanError::Infeasible(i)) = &r {
            assert_eq!(i.family, ConstraintFamily::StepRise, "{what}: {i}");
        }
        c.push(infeasible_case(p, what, r));
    }
    c.push(infeasible_case(
        p,
        "a current state that is not capturable",
        SKILL.plan(&PlanRequest {
            initial_state: Some(far_state(&base)),
            ..PlanRequest::new(base)
        }),
    ));
    c.push(infeasible_case(
        p,
        "friction too low for any gait (QP certificate)",
        low_friction_skill().plan(&PlanRequest::new(Task::Task1.footholds(&ROBOT))),
    ));

    let l = "unusable skill (library API)";
    let one = DemoSet {
        demos: SET.demos[..1].to_vec(),
        ..SET.clone()
    };
    c.push(learn_case(
        l,
        "a single demonstration",
        Skill::learn(
            &ROBOT,
            &one,
            &ROBOT,
            &LearnConfig::default(),
            &Formulation::safegait(),
        ),
    ));
    let mut nan = SET.clone();
    nan.demos[1].eta[17][4] = f64::NAN;
    c.push(learn_case(
        l,
        "NaN in a demonstration",
        Skill::learn(
            &ROBOT,
            &nan,
            &ROBOT,
            &LearnConfig::default(),
            &Formulation::safegait(),
        ),
    ));
    let mut cfg = LearnConfig::default();
    cfg.kmp.h = 0.0;
    c.push(learn_case(
        l,
        "kernel width h = 0",
        Skill::learn(&ROBOT, &SET, &ROBOT, &cfg, &Formulation::safegait()),
    ));
    let cfg = LearnConfig {
        dense_dt_s: 0.0,
        ..LearnConfig::default()
    };
    c.push(learn_case(
        l,
        "dense grid spacing 0",
        Skill::learn(&ROBOT, &SET, &ROBOT, &cfg, &Formulation::safegait()),
    ));
    let mut cfg = LearnConfig::default();
    cfg.gmm.components = 0;
    c.push(learn_case(
        l,
        "no GMM component",
        Skill::learn(&ROBOT, &SET, &ROBOT, &cfg, &Formulation::safegait()),
    ));

    let sc = "scenario TOML";
    let sf_ = Some("scenario.toml");
    for (what, field, text) in SCENARIO_CASES {
        c.push(input_case(sc, what, sf_, Some(field), true, scenario(text)));
    }

    let st = "state file (plan --state)";
    let sf = Some("state.toml");
    let state = |t: &str| {
        safegait::model::state::parse_state(t, false).map_err(|e| e.in_file("state.toml"))
    };
    let state_json =
        |t: &str| safegait::model::state::parse_state(t, true).map_err(|e| e.in_file("state.json"));
    c.push(input_case(
        st,
        "8 numbers (dc has 2)",
        sf,
        Some("dc"),
        true,
        state("c = [0.0, 0.0, 0.61]\ndc = [0.3, 0.0]\nddc = [0.0, 0.0, 0.0]\n"),
    ));
    c.push(input_case(
        st,
        "unknown key",
        sf,
        None,
        true,
        state("c = [0.0, 0.0, 0.61]\nvelocity = [0.3, 0.0, 0.0]\n"),
    ));
    c.push(input_case(
        st,
        "NaN",
        sf,
        Some("c"),
        true,
        state("c = [0.0, nan, 0.61]\n"),
    ));
    c.push(input_case(
        st,
        "JSON: 8 numbers (c has 2)",
        Some("state.json"),
        Some("c"),
        true,
        state_json(
            "{\n  \"c\": [0.0, 0.61],\n  \"dc\": [0.3, 0.0, 0.0],\n  \"ddc\": [0, 0, 0]\n}\n",
        ),
    ));

    let lg = "walking log (demos import)";
    let settings = safegait::demos::import::ImportSettings::new("walker2", 0.7, 0.2);
    let log = |t: &str| {
        safegait::demos::import::parse_log(t)
            .map(|mut l| {
                l.path = PathBuf::from("log.csv");
                l
            })
            .map_err(|e| e.in_file("log.csv"))
            .and_then(|l| {
                safegait::demos::import::import(&l, None, &settings, &mut |_, _| {})
                    .map(|i| i.kept.len())
            })
    };
    let mut no_contacts = String::from("# units: t s, cx m, cy m, cz m\nt,cx,cy,cz\n");
    for k in 0..20 {
        no_contacts.push_str(&format!(
            "{:.3},{:.3},0.0,0.61\n",
            5.0 + k as f64 * 0.01,
            k as f64 * 0.001
        ));
    }
    c.push(input_case(
        lg,
        "no contacts and no footsteps",
        Some("log.csv"),
        Some("left_contact"),
        true,
        log(&no_contacts),
    ));
    c.push(input_case(
        lg,
        "contact flags without the feet's positions",
        Some("log.csv"),
        Some("left_x"),
        true,
        log("t,cx,cy,cz,left_contact,right_contact\n0.0,0.0,0.0,0.61,true,true\n"),
    ));
    c.push(input_case(
        lg,
        "a contact flag that is not a flag",
        Some("log.csv"),
        Some("right_contact"),
        true,
        log(
            "t,cx,cy,cz,left_contact,right_contact,left_x,left_y,left_z,right_x,right_y,right_z\n\
0.0,0.0,0.0,0.61,true,maybe,0,0.1,0,0,-0.1,0\n",
        ),
    ));
    c.push(input_case(
        lg,
        "time going backwards",
        Some("log.csv"),
        Some("t"),
        true,
        log("t,cx,cy,cz\n1.0,0.0,0.0,0.61\n0.5,0.0,0.0,0.61\n"),
    ));
    c
}

/// Parse scenario text labelled `scenario.toml`, as `safegait walk scenario.toml` does.
fn scenario(text: &str) -> Result<safegait::walk::Scenario, InputError> {
    safegait::walk::Scenario::from_toml_str(
        text,
        Path::new("scenario.toml"),
        None,
        &safegait::walk::Overrides::default(),
    )
}

/// Scenario cases of issue 20 (items 6-8): (case, field the message must name, text).
const SCENARIO_CASES: [(&str, &str, &str); 17] = [
    (
        "a billion steps",
        "steps[0].count",
        "[[steps]]\nkind = \"straight\"\ncount = 1000000000\n",
    ),
    (
        "more than 200 steps in all",
        "steps[2].count",
        "[[steps]]\nkind = \"straight\"\ncount = 100\n[[steps]]\nkind = \"straight\"\ncount = 100\n[[steps]]\nkind = \"straight\"\ncount = 1\n",
    ),
    (
        "capture_steps = 1000000000",
        "simulation.capture_steps",
        "[simulation]\ncapture_steps = 1000000000\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "capture_steps = 0",
        "simulation.capture_steps",
        "[simulation]\ncapture_steps = 0\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "max_hold_s = 1e7",
        "simulation.max_hold_s",
        "[simulation]\nmax_hold_s = 1e7\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "a step time of 10 s",
        "timing.step_time_s",
        "robot = \"coman\"\n[timing]\nstep_time_s = 10\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "a per-step time of 0.3 s",
        "steps[0].step_time_s",
        "[[steps]]\nkind = \"straight\"\ncount = 2\nstep_time_s = 0.3\n",
    ),
    (
        "a double-support ratio of 0.01",
        "steps[0].double_support_ratio",
        "[[steps]]\nkind = \"straight\"\ncount = 2\ndouble_support_ratio = 0.01\n",
    ),
    (
        "5000 GMM components",
        "skill.components",
        "[skill]\ncomponents = 5000\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "a weight shift off the support polygon",
        "start.weight_shift_m",
        "[start]\nstate = \"rest\"\nweight_shift_m = 1e300\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "four coordinates in start.position_m",
        "start.position_m",
        "[start]\nposition_m = [0.25, -0.1, 0.07, 1.0]\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "a string as fourth coordinate",
        "start.position_m",
        "[start]\nposition_m = [0.25, -0.1, 0.07, \"yaw\"]\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "a start position beyond its range",
        "start.position_m",
        "[start]\nposition_m = [1e300, 0.0, 0.0]\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "101 stones",
        "steps[0].heights_m",
        "[[steps]]\nkind = \"stones\"\nheights_m = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
    ),
    (
        "a step length of 1e300 m",
        "steps[0].length_m",
        "[[steps]]\nkind = \"straight\"\ncount = 2\nlength_m = 1e300\n",
    ),
    (
        "a push of 1e9 N s",
        "push[0].impulse_Ns",
        "mass_kg = 60.0\n[[push]]\ntime_s = 0.5\nimpulse_Ns = 1e9\ndirection = \"left\"\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
    (
        "a DCM gain of 1e6",
        "controller.dcm_gain_per_s",
        "[controller]\ndcm_gain_per_s = 1e6\n[[steps]]\nkind = \"straight\"\ncount = 2\n",
    ),
];

/// A demonstration file with every time multiplied by `k` (velocities and accelerations are
/// left alone: only the time column matters for the checks that use it).
fn stretch_time(csv: &str, k: f64) -> String {
    let mut out = String::new();
    let mut header = false;
    for line in csv.lines() {
        if line.starts_with('#') || !header {
            header |= !line.starts_with('#');
            out.push_str(line);
        } else {
            let (t, rest) = line.split_once(',').expect("a data row");
            let t: f64 = t.parse().expect("a time");
            out.push_str(&format!("{:.9},{rest}", t * k));
        }
        out.push('\n');
    }
    out
}

fn low_friction_skill() -> Skill {
    let mut r = ROBOT.clone();
    r.friction_coefficient = 0.005;
    Skill::learn(
        &r,
        &SET,
        &ROBOT,
        &LearnConfig::default(),
        &Formulation::safegait(),
    )
    .expect("learn")
}

fn table(cases: &[Case]) -> String {
    let mut s = String::from("| input | case | exit | message |\n|---|---|---|---|\n");
    for c in cases {
        let msg = c.message.replace('|', "\\|").replace('\n', " ");
        s.push_str(&format!(
            "| {} | {} | {} | `` {} `` |\n",
            c.group, c.what, c.exit, msg
        ));
    }
    s
}

const TABLE_BEGIN: &str = "<!-- BEGIN GENERATED TABLE (crates/safegait/tests/hardening.rs) -->\n";
const TABLE_END: &str = "<!-- END GENERATED TABLE -->\n";

fn docs_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/bad-input.md")
}

#[test]
fn every_bad_input_is_refused_with_a_located_message_and_the_docs_table_is_current() {
    let cases = cases();
    for c in &cases {
        if let Some(f) = c.file {
            assert!(c.message.starts_with(f), "{}: {}", c.what, c.message);
        }
        if c.needs_line {
            let f = c.file.unwrap_or("");
            let rest = &c.message[f.len()..];
            assert!(
                rest.starts_with(':')
                    && rest[1..]
                        .chars()
                        .next()
                        .is_some_and(|ch| ch.is_ascii_digit()),
                "{}: no `file:line:` in {}",
                c.what,
                c.message
            );
        }
        if let Some(f) = c.field {
            assert!(
                c.message.contains(&format!("field `{f}`")),
                "{}: {}",
                c.what,
                c.message
            );
        }
        assert!(!c.message.contains("NaN m") && !c.message.is_empty());
        // One message per refusal: the field is named once (an error chain that repeats its
        // cause names it again), and numbers are printed with a sensible precision.
        assert!(
            c.message.matches("field `").count() <= 1,
            "{}: {}",
            c.what,
            c.message
        );
        let longest_digits = c
            .message
            .split(|ch: char| !ch.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(longest_digits <= 12, "{}: {}", c.what, c.message);
    }
    let generated = table(&cases);
    let path = docs_path();
    let doc = std::fs::read_to_string(&path).unwrap_or_default();
    let (head, tail) = match (doc.find(TABLE_BEGIN), doc.find(TABLE_END)) {
        (Some(a), Some(b)) if a < b => (
            doc[..a + TABLE_BEGIN.len()].to_string(),
            doc[b..].to_string(),
        ),
        _ => (
            format!("# Bad input\n\n{TABLE_BEGIN}"),
            TABLE_END.to_string(),
        ),
    };
    let want = format!("{head}{generated}{tail}");
    if std::env::var_os("SAFEGAIT_BLESS").is_some() {
        std::fs::write(&path, &want).expect("write docs/bad-input.md");
    } else {
        assert!(
            doc == want,
            "docs/bad-input.md is out of date: rerun with SAFEGAIT_BLESS=1 \
             (cargo test --release -p safegait --test hardening every_bad_input)"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Infeasible requests: the typed error's fields.

fn infeasibility(r: Result<Plan, PlanError>) -> Box<Infeasibility> {
    match r {
        Err(PlanError::Infeasible(i)) => i,
        Err(e) => panic!("expected Infeasible, got {e}"),
        Ok(p) => panic!("expected Infeasible, got a plan: {:?}", p.report),
    }
}

#[test]
fn infeasible_requests_name_step_phase_time_and_family() {
    let r = &*ROBOT;
    let base = Task::Task2.footholds(r);
    let touchdown = r.step_time_s - r.double_support_time_s() / 2.0;
    for left in [false, true] {
        let side = |f: Footholds| if left { f.mirrored() } else { f };
        let mut long = base;
        long.next.x = base.current.x + r.step_length_m.max + 0.01;
        let i = infeasibility(SKILL.plan(&PlanRequest::new(side(long))));
        assert_eq!(i.family, ConstraintFamily::StepLength);
        assert_eq!((i.step, i.phase), (Step::Second, Phase::Ds2));
        assert!((i.t_s - touchdown).abs() < 1e-12);
        assert_eq!(i.field.as_deref(), Some("next"));
        assert_eq!(i.source, Source::PhaseOne);

        let mut back = base;
        back.current.x = base.previous.x + r.step_length_m.min - 0.01;
        back.next.x = back.current.x + 0.1;
        let i = infeasibility(SKILL.plan(&PlanRequest::new(side(back))));
        assert_eq!(i.family, ConstraintFamily::StepLength);
        assert_eq!((i.step, i.phase, i.t_s), (Step::First, Phase::Ds1, 0.0));
        assert_eq!(i.field.as_deref(), Some("current"));

        let mut cross = base;
        cross.next.y = base.current.y - 0.02;
        let i = infeasibility(SKILL.plan(&PlanRequest::new(side(cross))));
        assert_eq!(i.family, ConstraintFamily::StepWidth);
        assert!(i.reason.contains("cross"), "{i}");

        let mut up = base;
        up.next.z = base.current.z + r.max_step_rise_m + 0.01;
        let i = infeasibility(SKILL.plan(&PlanRequest::new(side(up))));
        assert_eq!(i.family, ConstraintFamily::StepRise);

        let i = infeasibility(SKILL.plan(&PlanRequest {
            initial_state: Some(if left {
                safegait::model::state::mirror_eta(&far_state(&base))
            } else {
                far_state(&base)
            }),
            ..PlanRequest::new(side(base))
        }));
        assert_eq!(i.family, ConstraintFamily::Row(Family::Dcm));
        assert_eq!((i.step, i.phase, i.t_s), (Step::First, Phase::Ds1, 0.0));
        assert_eq!(i.field.as_deref(), Some("initial_state"));
    }
    let i = infeasibility(low_friction_skill().plan(&PlanRequest::new(base)));
    assert_eq!(i.source, Source::Certificate);
    assert!(!i.conflicting.is_empty(), "{i}");
    let s = i.to_string();
    for part in [i.phase.name(), i.family.name(), "t = "] {
        assert!(s.contains(part), "{s} lacks {part}");
    }
}

/// Post-solve verification is always on: with row generation cut short (one round, no
/// margins) many plans violate rows between the rows that entered the QP; none of them may
/// come back as `Ok`, and every `Ok` plan holds every row (checked independently) at the
/// dense grid's times within the verification tolerance.
#[test]
fn a_plan_beyond_tolerance_is_never_returned_as_ok() {
    let r = &*ROBOT;
    let settings = PlannerSettings {
        max_rounds: 1,
        margin_length_m: 0.0,
        margin_accel_mps2: 0.0,
        ..PlannerSettings::default()
    };
    let mut rng = Rng::new(6);
    let (mut ok, mut unsafe_) = (0, 0);
    for _ in 0..40 {
        let f = random_footholds(&mut rng, r, 0.01);
        match SKILL.plan_with(&PlanRequest::new(f), &settings) {
            Ok(plan) => {
                ok += 1;
                assert!(plan.report.verified);
                let worst = plan
                    .times()
                    .iter()
                    .map(|&t| violation(r, &plan.footholds, t, &plan.eval(t)))
                    .fold(0.0, f64::max);
                assert!(worst <= 1e-6 + 1e-9, "Ok plan violates by {worst}");
            }
            Err(PlanError::Unsafe { report, plan }) => {
                unsafe_ += 1;
                assert!(!report.verified);
                assert!(
                    report.violation_max_dense > settings.verify_tol || !report.warnings.is_empty(),
                    "{report:?}"
                );
                assert!(!plan.report.verified);
            }
            Err(PlanError::Infeasible(_)) => {}
            Err(e) => panic!("{e}"),
        }
    }
    assert!(
        unsafe_ > 0,
        "the test needs plans beyond tolerance ({ok} ok)"
    );
    // And with the default settings the same requests verify.
    let mut rng = Rng::new(6);
    for _ in 0..5 {
        let f = random_footholds(&mut rng, r, 0.01);
        match SKILL.plan(&PlanRequest::new(f)) {
            Ok(p) => assert!(p.report.verified),
            Err(PlanError::Infeasible(_)) => {}
            Err(e) => panic!("{e}"),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Random requests inside and outside the limits.

/// Footholds with both steps inside the robot's limits (`inset` metres inside each bound),
/// heights within the rise limit, either support side, anywhere in the plane.
fn random_footholds(rng: &mut Rng, r: &Robot, inset: f64) -> Footholds {
    let lx = r.step_length_m;
    let ly = r.step_width_right_m;
    let rise = r.max_step_rise_m - inset;
    let l1 = rng.uniform_in(lx.min + inset, lx.max - inset);
    let w1 = rng.uniform_in(ly.min + inset, ly.max - inset);
    let l2 = rng.uniform_in(lx.min + inset, lx.max - inset);
    let w2 = rng.uniform_in(ly.min + inset, ly.max - inset);
    let z0 = rng.uniform_in(-0.5, 0.5);
    let h1 = rng.uniform_in(-rise, rise);
    let h2 = rng.uniform_in(-rise, rise);
    let (ox, oy) = (rng.uniform_in(-2.0, 2.0), rng.uniform_in(-2.0, 2.0));
    let f = Footholds {
        previous: Vector3::new(ox, oy + w1, z0),
        current: Vector3::new(ox + l1, oy, z0 + h1),
        next: Vector3::new(ox + l1 + l2, oy + w2, z0 + h1 + h2),
        support: Side::Right,
        yaw: [0.0; 3],
    };
    if rng.uniform() < 0.5 { f.mirrored() } else { f }
}

/// Tolerances of the independent checks: at the planner's own 1 ms grid times, the
/// verification tolerance; between them (half a millisecond off), a bound on how far the
/// continuous trajectory may bulge out (row units, m or m/s^2). Between grid times the rows
/// are only protected by the planner's margins, and at a phase switch the support region
/// jumps (e.g. the hull of both soles to the next sole at T + T_d/2) while the CoP is
/// continuous, so a CoP on the hull's part outside the next sole at the last double-support
/// time is outside it for the half millisecond after; measured up to 2.1e-4 m.
const GRID_TOL: f64 = 1e-6;
const BETWEEN_TOL: f64 = 1e-3;

/// What the random requests inside the limits gave.
#[derive(Debug, Default, Clone, Copy)]
struct Tally {
    verified: usize,
    infeasible: usize,
    failed: usize,
    /// Of the failures: verified safe plans whose CoM still moves at >= 1 mm/s at 2T.
    not_at_rest: usize,
    /// Largest CoM speed at 2T of a verified plan (m/s).
    worst_end_speed: f64,
    /// Verified plans also checked half-way between the grid times.
    checked_between: usize,
    /// Largest independent violation at the 1 ms grid times and half-way between them.
    worst_grid: f64,
    worst_between: f64,
}

/// Independent violation at the plan's own 1 ms times (its samples there).
fn worst_on_grid(plan: &Plan) -> (f64, f64) {
    let mut worst = (0.0, 0.0);
    for (&t, e) in plan.times().iter().zip(&plan.samples) {
        let v = violation(&ROBOT, &plan.footholds, t, e);
        if v > worst.0 {
            worst = (v, t);
        }
    }
    worst
}

/// Plan `f` and check the result independently; `Ok(true)` for a verified plan that ends at
/// rest, `Ok(false)` for a typed infeasibility from the certificate, `Err` otherwise.
fn plan_and_check(
    planner: &mut safegait::plan::Planner,
    f: Footholds,
    heights: Option<[f64; 3]>,
    between: bool,
    tally: &mut Tally,
) -> Result<bool, String> {
    let req = PlanRequest {
        com_heights_m: heights,
        ..PlanRequest::new(f)
    };
    match planner.plan(&req) {
        Ok(plan) => {
            if !plan.samples.iter().all(safegait::model::state::all_finite) {
                return Err(format!("non-finite sample for {f:?}"));
            }
            let (g, gt) = worst_on_grid(&plan);
            // Evaluating the plan off its grid costs ~10x the plan itself: the long run
            // does it for a sample of the plans.
            let (b, bt) = if between {
                tally.checked_between += 1;
                worst_between_grid(&plan, &ROBOT)
            } else {
                (0.0, 0.0)
            };
            tally.worst_grid = tally.worst_grid.max(g);
            tally.worst_between = tally.worst_between.max(b);
            if g > GRID_TOL {
                return Err(format!(
                    "grid violation {g:.3e} at t = {gt} for {f:?} heights {heights:?}"
                ));
            }
            if b > BETWEEN_TOL {
                return Err(format!(
                    "violation {b:.3e} between grid times at t = {bt} for {f:?} heights {heights:?}"
                ));
            }
            let speed = speed_at_end(&plan);
            tally.worst_end_speed = tally.worst_end_speed.max(speed);
            if speed >= 1e-3 {
                tally.not_at_rest += 1;
                return Err(format!(
                    "end speed {speed:.3e} for {f:?} heights {heights:?}"
                ));
            }
            Ok(true)
        }
        Err(PlanError::Infeasible(i)) if i.source == Source::Certificate => Ok(false),
        Err(e) => Err(format!("{e} for {f:?} heights {heights:?}")),
    }
}

/// Nominal CoM heights for a crouched or stretched gait, half of the time. (Before rest at
/// 2T was built into the basis, `Formulation::terminal_rest`, crouching 2.3-4 cm below z_c
/// left 1 in 100 plans moving at 1.1-2.4 mm/s at 2T; now every request here crouches or
/// stretches half of the time.)
fn random_heights(rng: &mut Rng, r: &Robot, crouch: bool) -> Option<[f64; 3]> {
    if !crouch || rng.uniform() < 0.5 {
        return None;
    }
    // Crouching or stretching within +-4 cm of z_c (inside the height limits).
    let zc = r.nominal_com_height_m;
    let h = rng.uniform_in(-0.04, 0.04);
    Some([zc + h, zc + h + rng.uniform_in(-0.01, 0.01), zc + h])
}

/// `n` random requests inside the limits; every `between_every`-th plan is also checked
/// between the grid times.
fn run_random(
    seed: u64,
    n: usize,
    between_every: usize,
    crouch: bool,
    progress: bool,
) -> (Tally, Vec<String>) {
    let r = &*ROBOT;
    let mut rng = Rng::new(seed);
    let mut planner = SKILL.planner();
    let mut tally = Tally::default();
    let mut failures = Vec::new();
    for k in 0..n {
        let f = random_footholds(&mut rng, r, 0.005);
        let heights = random_heights(&mut rng, r, crouch);
        let between = k % between_every.max(1) == 0;
        match plan_and_check(&mut planner, f, heights, between, &mut tally) {
            Ok(true) => tally.verified += 1,
            Ok(false) => tally.infeasible += 1,
            Err(e) => {
                tally.failed += 1;
                if progress && tally.failed <= 50 {
                    eprintln!("failure {}: plan {k}: {e}", tally.failed);
                }
                if failures.len() < 20 {
                    failures.push(e);
                }
            }
        }
        if progress && (k + 1) % 500 == 0 {
            eprintln!(
                "random plans: {} done: {} verified, {} infeasible (certificate), {} failed ({} of them safe but not at rest, worst end speed {:.2e} m/s); worst independent violation {:.2e} on the grid, {:.2e} between grid times ({} plans checked there)",
                k + 1,
                tally.verified,
                tally.infeasible,
                tally.failed,
                tally.not_at_rest,
                tally.worst_end_speed,
                tally.worst_grid,
                tally.worst_between,
                tally.checked_between
            );
        }
    }
    (tally, failures)
}

#[test]
fn random_requests_inside_the_limits_give_verified_plans_that_end_at_rest() {
    let n = std::env::var("SAFEGAIT_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60);
    let (tally, failures) = run_random(0x5afe_6a17, n, 1, true, false);
    assert!(failures.is_empty(), "{tally:?}: {failures:#?}");
    assert!(tally.verified > n / 2, "{tally:?}");
}

/// The long variant (issue 6: at least 10^5 random plans, half of them crouched or
/// stretched). `SAFEGAIT_LONG_CASES` overrides
/// the count; progress goes to stderr every 500 plans (`-- --ignored --nocapture`).
#[test]
#[ignore = "long: 10^5 plans, one to two hours"]
fn long_random_requests_inside_the_limits() {
    let n = std::env::var("SAFEGAIT_LONG_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let (tally, failures) = run_random(0x10_0000, n, 50, true, true);
    eprintln!("random plans: {n} requests: {tally:?}");
    for f in &failures {
        eprintln!("failure: {f}");
    }
    assert!(failures.is_empty(), "{tally:?}: {failures:#?}");
}

/// Which limit an out-of-limits request breaks.
#[derive(Debug, Clone, Copy)]
enum Break {
    Long,
    Short,
    Wide,
    Narrow,
    Cross,
    Rise,
}

fn outside_strategy() -> impl Strategy<Value = (Footholds, Break, bool, f64)> {
    (
        any::<u64>(),
        prop_oneof![
            Just(Break::Long),
            Just(Break::Short),
            Just(Break::Wide),
            Just(Break::Narrow),
            Just(Break::Cross),
            Just(Break::Rise)
        ],
        any::<bool>(),
        0.001f64..0.5,
    )
        .prop_map(|(seed, b, second, by)| {
            let r = &*ROBOT;
            let mut rng = Rng::new(seed);
            let f = random_footholds(&mut rng, r, 0.005);
            // Work in right support; mirror back at the end.
            let left = f.support == Side::Left;
            let mut f = if left { f.mirrored() } else { f };
            let (from, to) = if second {
                (f.current, f.next)
            } else {
                (f.previous, f.current)
            };
            // The y sign of this step for right support: +1 for the second step (standing
            // on the right foot), -1 for the first (standing on the left foot).
            let sy = if second { 1.0 } else { -1.0 };
            let mut d = to - from;
            match b {
                Break::Long => d.x = r.step_length_m.max + by,
                Break::Short => d.x = r.step_length_m.min - by,
                Break::Wide => d.y = sy * (r.step_width_right_m.max + by),
                Break::Narrow => d.y = sy * (r.step_width_right_m.min - 0.3 * by - 0.001),
                Break::Cross => d.y = -sy * 0.3 * by,
                Break::Rise => {
                    d.z = (r.max_step_rise_m + by) * if seed % 2 == 0 { 1.0 } else { -1.0 }
                }
            }
            let shift = from + d - to;
            if second {
                f.next += shift;
            } else {
                // Keep the second step as it was: move `next` with `current`.
                f.current += shift;
                f.next += shift;
            }
            (if left { f.mirrored() } else { f }, b, second, by)
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("SAFEGAIT_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64),
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261216),
        ..ProptestConfig::default()
    })]

    /// Random requests outside the limits: the typed error, naming the step that breaks
    /// them and the right family, never a plan.
    #[test]
    fn random_requests_outside_the_limits_get_the_typed_error((f, b, second, _by) in outside_strategy()) {
        let i = match SKILL.plan(&PlanRequest::new(f)) {
            Err(PlanError::Infeasible(i)) => i,
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
            Ok(_) => return Err(TestCaseError::fail(format!("planned {f:?}"))),
        };
        let family = match b {
            Break::Long | Break::Short => ConstraintFamily::StepLength,
            Break::Wide | Break::Narrow | Break::Cross => ConstraintFamily::StepWidth,
            Break::Rise => ConstraintFamily::StepRise,
        };
        prop_assert_eq!(i.family, family, "{}", i);
        prop_assert_eq!(i.step, if second { Step::Second } else { Step::First });
        prop_assert_eq!(i.field.as_deref(), Some(if second { "next" } else { "current" }));
        prop_assert_eq!(i.source, Source::PhaseOne);
        if matches!(b, Break::Cross) {
            prop_assert!(i.reason.contains("cross"), "{}", i);
        }
    }

    /// A current state pushed away from the plan's start: either it is planned from (the
    /// plan starts there and is verified), or it is refused as not capturable with the
    /// typed error (phase one: its DCM is outside the region at t = 0), or the closest safe
    /// plan starts elsewhere (NotCapturable) — never an Ok plan that does not start there.
    #[test]
    fn pushed_states_are_planned_from_or_refused(vx in -1.5f64..1.5, vy in -1.5f64..1.5, seed in any::<u64>()) {
        let r = &*ROBOT;
        let mut rng = Rng::new(seed);
        let f = random_footholds(&mut rng, r, 0.02);
        let base = match SKILL.plan(&PlanRequest::new(f)) {
            Ok(p) => p,
            Err(_) => return Ok(()),
        };
        let mut s = base.eval(0.0);
        s[3] += vx;
        s[4] += vy;
        match SKILL.plan(&PlanRequest { initial_state: Some(s), ..PlanRequest::new(f) }) {
            Ok(plan) => {
                let e = plan.eval(0.0);
                for k in 0..3 {
                    prop_assert!((e[k] - s[k]).abs() <= 1e-3);
                }
                prop_assert!(worst_between_grid(&plan, r).0 <= 1e-4);
            }
            Err(PlanError::Infeasible(i)) => {
                prop_assert_eq!(i.t_s, 0.0);
                prop_assert_eq!(i.phase, Phase::Ds1);
                // The walk's fallback: plan from the nearest capturable state instead.
                let settings = PlannerSettings {
                    project_uncapturable_state: true,
                    ..PlannerSettings::default()
                };
                let req = PlanRequest { initial_state: Some(s), ..PlanRequest::new(f) };
                match SKILL.plan_with(&req, &settings) {
                    Err(PlanError::NotCapturable { plan, binding, .. }) => {
                        prop_assert!(plan.report.verified);
                        prop_assert!(binding[0].starts_with("dcm/ds1/") && binding[0].contains("velocity changed"));
                        prop_assert!(worst_on_grid(&plan).0 <= GRID_TOL);
                        prop_assert!(speed_at_end(&plan) < 1e-3);
                    }
                    // A height outside the limits, or rows no plan from that state meets.
                    Err(PlanError::Infeasible(_)) => {}
                    Err(e) => return Err(TestCaseError::fail(format!("projected: {e}"))),
                    Ok(_) => return Err(TestCaseError::fail("a refused state planned as capturable")),
                }
            }
            Err(PlanError::NotCapturable { error_m, .. }) => prop_assert!(error_m > 1e-3),
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Numerical robustness of learning.

/// Learn from `set` with `config`; then either a usable skill whose reference is finite and
/// whose plans on the paper's tasks are finite and verified or refused with a typed error, or
/// a typed learning error. Returns a one-line outcome.
fn robust(set: &DemoSet, config: &LearnConfig) -> String {
    let skill = match Skill::learn(&ROBOT, set, &ROBOT, config, &Formulation::safegait())
        .map_err(Error::from)
    {
        Ok(s) => s,
        Err(e @ (Error::Learn(_) | Error::Input(_))) => {
            let msg = e.to_string();
            assert!(!msg.is_empty());
            return format!("refused: {msg}");
        }
        Err(e) => panic!("unexpected error kind: {e}"),
    };
    let reference = skill.reference();
    assert!(
        reference
            .mean
            .iter()
            .chain(reference.cov.iter().map(|_| &reference.mean[0]))
            .all(safegait::model::state::all_finite),
        "non-finite reference mean"
    );
    assert!(
        reference
            .cov
            .iter()
            .all(|c| c.iter().all(|v| v.is_finite())),
        "non-finite reference covariance"
    );
    let mut outcomes = Vec::new();
    for task in [Task::Task1, Task::Task2] {
        match skill.plan(&PlanRequest::new(task.footholds(&ROBOT))) {
            Ok(plan) => {
                assert!(plan.samples.iter().all(safegait::model::state::all_finite));
                assert!(plan.coefficients().iter().all(|v| v.is_finite()));
                let rep = &plan.report;
                for v in [
                    rep.desired_point_error_max_m,
                    rep.violation_max_dense,
                    rep.cop_outside_support_max_m,
                ] {
                    assert!(v.is_finite(), "{rep:?}");
                }
                // Between grid times the DS2 -> SS2 support switch allows a few 1e-4 (see
                // `GRID_TOL`); h = 1 measured 2.4e-4 at t = 0.7705 s.
                let (v, at) = worst_between_grid(&plan, &ROBOT);
                assert!(v <= BETWEEN_TOL, "violation {v} at {at}");
                outcomes.push("verified".to_string());
            }
            Err(PlanError::Unsafe { report, plan }) => {
                // A skill that cannot follow its rows between grid points is reported, with
                // finite numbers, never returned as valid.
                assert!(plan.samples.iter().all(safegait::model::state::all_finite));
                assert!(report.violation_max_dense.is_finite());
                outcomes.push("unsafe (refused)".into());
            }
            Err(e @ PlanError::Infeasible(_)) => {
                assert!(!e.to_string().contains("NaN"), "{e}");
                outcomes.push("infeasible (refused)".into());
            }
            Err(e) => panic!("unexpected plan error: {e}"),
        }
    }
    format!("learned; task1 {}, task2 {}", outcomes[0], outcomes[1])
}

#[test]
fn identical_and_repeated_demonstrations_learn_without_nan() {
    let d0 = SET.demos[0].clone();
    let identical = DemoSet {
        demos: (0..4)
            .map(|k| Demonstration {
                name: format!("copy_{k}"),
                ..d0.clone()
            })
            .collect(),
        ..SET.clone()
    };
    let out = robust(&identical, &LearnConfig::default());
    assert!(out.starts_with("learned"), "{out}");
    let repeated = DemoSet {
        demos: vec![d0.clone(), d0.clone(), SET.demos[1].clone()],
        ..SET.clone()
    };
    let out = robust(&repeated, &LearnConfig::default());
    assert!(out.starts_with("learned"), "{out}");
}

#[test]
fn very_noisy_demonstrations_learn_without_nan() {
    let mut rng = Rng::new(99);
    let mut noisy = SET.clone();
    for d in &mut noisy.demos {
        for e in &mut d.eta {
            for k in 0..9 {
                // 2 cm, 0.2 m/s, 2 m/s^2: forty to a hundred times the shipped noise.
                let sigma = [0.02, 0.2, 2.0][k / 3];
                e[k] += sigma * rng.normal();
            }
        }
    }
    let out = robust(&noisy, &LearnConfig::default());
    assert!(!out.is_empty());
}

#[test]
fn extreme_kernel_widths_and_regularisation_give_no_nan() {
    for h in [1e-6, 1e-2, 1.0, 1e3, 1e5, 1e8] {
        let mut cfg = LearnConfig::default();
        cfg.kmp.h = h;
        let out = robust(&SET, &cfg);
        eprintln!("h = {h:e}: {out}");
    }
    for lambda in [1e-12, 1e12] {
        let mut cfg = LearnConfig::default();
        cfg.kmp.lambda = lambda;
        let out = robust(&SET, &cfg);
        eprintln!("lambda = {lambda:e}: {out}");
    }
    for h in [f64::NAN, f64::INFINITY, -1.0] {
        let mut cfg = LearnConfig::default();
        cfg.kmp.h = h;
        assert!(matches!(
            Skill::learn(&ROBOT, &SET, &ROBOT, &cfg, &Formulation::safegait()),
            Err(LearnError::Unusable(_))
        ));
    }
}
