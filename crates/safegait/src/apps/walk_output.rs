//! The files of `safegait walk --out DIR`: `trajectory.csv` (every 1 ms tick), `footsteps.csv`,
//! `plans.csv`, `walk.json` ([`walk_json`], also what `safegait walk --json` prints) and the
//! SVG plots of [`super::report::walk_plots`]. Numbers have a fixed precision and rows a
//! fixed order, so identical inputs give identical bytes (except the plan times in
//! `walk.json`, which are wall-clock measurements).

use crate::util::table::{Cell, CsvText, f, s};
use crate::walk::footsteps::Foothold;
use crate::walk::runner::WalkResult;
use crate::walk::scenario::Scenario;

/// The JSON report of `safegait walk --json` (and `walk.json`): the walk's summary (keys of
/// the issue first: fell, stopped, final_speed_mps, violation_max_grid, violation_max_dense,
/// cop_outside_support_max_m, steps, plans, plan_ms {median, max}) plus the scenario's
/// description and file. The Python package's `WalkResult.summary` is this object.
pub fn walk_json(scenario: &Scenario, result: &WalkResult) -> serde_json::Value {
    let mut v = serde_json::to_value(&result.summary).unwrap_or(serde_json::Value::Null);
    if let Some(obj) = v.as_object_mut() {
        obj.insert("description".into(), scenario.description.clone().into());
        obj.insert(
            "scenario_file".into(),
            scenario.path.display().to_string().into(),
        );
    }
    v
}

/// Columns of `trajectory.csv` with their units.
pub const TRAJECTORY_UNITS: [(&str, &str); 37] = [
    ("t", "s"),
    ("cycle", "-"),
    ("phase", "-"),
    ("cx", "m"),
    ("cy", "m"),
    ("cz", "m"),
    ("dcx", "m/s"),
    ("dcy", "m/s"),
    ("dcz", "m/s"),
    ("ddcx", "m/s^2"),
    ("ddcy", "m/s^2"),
    ("ddcz", "m/s^2"),
    ("ref_cx", "m"),
    ("ref_cy", "m"),
    ("ref_cz", "m"),
    ("dcm_x", "m"),
    ("dcm_y", "m"),
    ("dcm_ref_x", "m"),
    ("dcm_ref_y", "m"),
    ("dcm_x_lo", "m"),
    ("dcm_x_hi", "m"),
    ("dcm_y_lo", "m"),
    ("dcm_y_hi", "m"),
    ("cop_x", "m"),
    ("cop_y", "m"),
    ("cop_ref_x", "m"),
    ("cop_ref_y", "m"),
    ("support_z", "m"),
    ("omega", "1/s"),
    ("left_x", "m"),
    ("left_y", "m"),
    ("left_z", "m"),
    ("left_contact", "-"),
    ("right_x", "m"),
    ("right_y", "m"),
    ("right_z", "m"),
    ("right_contact", "-"),
];

/// Columns of `trajectory.csv` (the header row).
pub const TRAJECTORY_COLUMNS: &str = "t,cycle,phase,cx,cy,cz,dcx,dcy,dcz,ddcx,ddcy,ddcz,\
ref_cx,ref_cy,ref_cz,dcm_x,dcm_y,dcm_ref_x,dcm_ref_y,dcm_x_lo,dcm_x_hi,dcm_y_lo,dcm_y_hi,\
cop_x,cop_y,cop_ref_x,cop_ref_y,support_z,omega,\
left_x,left_y,left_z,left_contact,right_x,right_y,right_z,right_contact";

/// `trajectory.csv`: one row per tick: time, cycle, phase, the simulated CoM state
/// (position, velocity, applied acceleration), the reference CoM, the simulated and
/// reference DCM, the plan's DCM bounds, the applied and reference CoP, the support height,
/// omega (eq. 8) and both feet (position of the current or last contact, contact flag
/// `true`/`false`).
pub fn trajectory_csv(result: &WalkResult) -> String {
    let mut out = CsvText::new(&TRAJECTORY_UNITS);
    let mut row: Vec<Cell> = Vec::with_capacity(TRAJECTORY_UNITS.len());
    for x in &result.samples {
        row.clear();
        row.push(f(x.t, 3));
        row.push(Cell::Int(x.cycle as i64));
        row.push(s(x.phase));
        row.extend(x.eta.iter().map(|v| f(*v, 6)));
        row.extend(x.eta_ref.iter().take(3).map(|v| f(*v, 6)));
        row.extend(
            x.dcm
                .iter()
                .chain(&x.dcm_ref)
                .chain(x.dcm_bounds.iter().flatten())
                .chain(&x.cop)
                .chain(&x.cop_ref)
                .map(|v| f(*v, 6)),
        );
        row.push(f(x.support_z, 6));
        row.push(f(x.omega, 6));
        for foot in &x.feet {
            row.extend(foot[..3].iter().map(|v| f(*v, 6)));
            row.push(Cell::Bool(foot[3] != 0.0));
        }
        out.row(&row);
    }
    out.finish()
}

/// `footsteps.csv`: every foothold of the scenario with its side, the timing of the step
/// that lands on it, the nominal CoM height above it, the generator segment, and whether
/// the walk put a foot on it (`true`/`false`), and its heading `yaw` (rad).
pub fn footsteps_csv(scenario: &Scenario, result: &WalkResult) -> String {
    let used = used_footholds(result);
    let mut out = CsvText::new(&[
        ("index", "-"),
        ("x", "m"),
        ("y", "m"),
        ("z", "m"),
        ("side", "-"),
        ("step_time_s", "s"),
        ("double_support_ratio", "-"),
        ("com_height_m", "m"),
        ("segment", "-"),
        ("taken", "-"),
        ("yaw", "rad"),
    ]);
    for fh in &scenario.footholds {
        let seg = fh
            .origin
            .segment
            .map(|i| format!("steps[{i}]"))
            .unwrap_or_else(|| "start".into());
        out.row((
            Cell::Int(fh.index as i64),
            f(fh.position[0], 6),
            f(fh.position[1], 6),
            f(fh.position[2], 6),
            s(fh.side.name()),
            f(fh.timing.step_time_s, 3),
            f(fh.timing.double_support_ratio, 3),
            f(fh.com_height_m, 6),
            s(seg),
            Cell::Bool(fh.index < used),
            f(fh.yaw, 6),
        ));
    }
    out.finish()
}

/// Number of footholds used by the walk: up to the last plan's `next` (a fall may end
/// the walk before the foot lands there).
pub fn used_footholds(result: &WalkResult) -> usize {
    result.plans.last().map(|p| p.cycle + 3).unwrap_or(2)
}

/// The footholds the walk used.
pub fn taken<'a>(scenario: &'a Scenario, result: &WalkResult) -> &'a [Foothold] {
    let n = used_footholds(result).min(scenario.footholds.len());
    &scenario.footholds[..n]
}

/// `plans.csv`: one row per executed plan (no timings, so that the file is reproducible).
pub fn adjustments_csv(result: &WalkResult) -> String {
    let mut cols: Vec<(&str, &str)> = vec![
        ("cycle", "-"),
        ("t_s", "s"),
        ("trigger", "-"),
        ("foothold", "-"),
    ];
    for n in [
        "original_x",
        "original_y",
        "original_z",
        "adjusted_x",
        "adjusted_y",
        "adjusted_z",
    ] {
        cols.push((n, "m"));
    }
    cols.extend([
        ("original_step_time_s", "s"),
        ("step_time_s", "s"),
        ("original_double_support_ratio", "-"),
        ("double_support_ratio", "-"),
        ("adjusted", "-"),
        ("candidates", "-"),
        ("ranked", "-"),
        ("reason", "-"),
    ]);
    let mut out = CsvText::new(&cols);
    for a in &result.summary.step_adjustments {
        let mut row = vec![
            Cell::Int(a.cycle as i64),
            f(a.time_s, 3),
            s(a.trigger.clone()),
            Cell::Int(a.foothold as i64),
        ];
        row.extend(a.original.iter().map(|v| f(*v, 6)));
        match a.adjusted {
            Some(p) => row.extend(p.iter().map(|v| f(*v, 6))),
            None => row.extend([s(""), s(""), s("")]),
        }
        row.extend([
            f(a.original_step_time_s, 3),
            f(a.step_time_s, 3),
            f(a.original_double_support_ratio, 3),
            f(a.double_support_ratio, 3),
            Cell::Bool(a.adjusted.is_some()),
            Cell::Int(a.candidates as i64),
            Cell::Int(a.ranked as i64),
            s(a.reason.clone()),
        ]);
        out.row(&row);
    }
    out.finish()
}

/// `plans.csv`: one row per executed plan.
pub fn plans_csv(result: &WalkResult) -> String {
    let mut cols: Vec<(&str, &str)> = vec![
        ("cycle", "-"),
        ("start_s", "s"),
        ("step_time_s", "s"),
        ("final", "-"),
        ("outcome", "-"),
    ];
    for n in [
        "prev_x", "prev_y", "prev_z", "cur_x", "cur_y", "cur_z", "next_x", "next_y", "next_z",
    ] {
        cols.push((n, "m"));
    }
    cols.extend([
        ("violation_max_grid", "row"),
        ("violation_max_dense", "row"),
        ("cop_outside_support_max_m", "m"),
        ("desired_point_error_max_m", "m"),
    ]);
    let mut out = CsvText::new(&cols);
    for p in &result.summary.plan_details {
        let mut row = vec![
            Cell::Int(p.cycle as i64),
            f(p.start_s, 3),
            f(p.step_time_s, 3),
            Cell::Bool(p.final_plan),
            s(p.outcome.clone()),
        ];
        row.extend(p.footholds.iter().flatten().map(|v| f(*v, 6)));
        row.extend(
            [
                p.violation_max_grid,
                p.violation_max_dense,
                p.cop_outside_support_max_m,
                p.desired_point_error_max_m,
            ]
            .map(|v| Cell::Sci(v, 3)),
        );
        out.row(&row);
    }
    out.finish()
}
