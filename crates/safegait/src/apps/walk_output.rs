//! The files of `safegait walk --out DIR`: `trajectory.csv` (every 1 ms tick), `footsteps.csv`,
//! `plans.csv`, `walk.json` ([`walk_json`], also what `safegait walk --json` prints) and the
//! SVG plots of [`super::report::walk_plots`]. Numbers have a fixed precision and rows a
//! fixed order, so identical inputs give identical bytes (except the plan times in
//! `walk.json`, which are wall-clock measurements).

use std::fmt::Write as _;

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

/// Columns of `trajectory.csv`.
pub const TRAJECTORY_COLUMNS: &str = "t,cycle,phase,cx,cy,cz,dcx,dcy,dcz,ddcx,ddcy,ddcz,\
ref_cx,ref_cy,ref_cz,dcm_x,dcm_y,dcm_ref_x,dcm_ref_y,dcm_x_lo,dcm_x_hi,dcm_y_lo,dcm_y_hi,\
cop_x,cop_y,cop_ref_x,cop_ref_y,support_z,omega,\
left_x,left_y,left_z,left_contact,right_x,right_y,right_z,right_contact";

/// `trajectory.csv`: one row per tick: time, cycle, phase, the simulated CoM state
/// (position, velocity, applied acceleration), the reference CoM, the simulated and
/// reference DCM, the plan's DCM bounds, the applied and reference CoP, the support height,
/// omega (eq. 8) and both feet (position of the current or last contact, contact flag).
pub fn trajectory_csv(result: &WalkResult) -> String {
    let mut s = String::with_capacity(result.samples.len() * 320);
    s.push_str(TRAJECTORY_COLUMNS);
    s.push('\n');
    for x in &result.samples {
        let _ = write!(s, "{:.3},{},{}", x.t, x.cycle, x.phase);
        for v in x.eta.iter() {
            let _ = write!(s, ",{v:.6}");
        }
        for v in x.eta_ref.iter().take(3) {
            let _ = write!(s, ",{v:.6}");
        }
        for v in x
            .dcm
            .iter()
            .chain(&x.dcm_ref)
            .chain(x.dcm_bounds.iter().flatten())
            .chain(&x.cop)
            .chain(&x.cop_ref)
        {
            let _ = write!(s, ",{v:.6}");
        }
        let _ = write!(s, ",{:.6},{:.6}", x.support_z, x.omega);
        for foot in &x.feet {
            let _ = write!(
                s,
                ",{:.6},{:.6},{:.6},{}",
                foot[0], foot[1], foot[2], foot[3] as u8
            );
        }
        s.push('\n');
    }
    s
}

/// `footsteps.csv`: every foothold of the scenario with its side, the timing of the step
/// that lands on it, the nominal CoM height above it, the generator segment, and whether
/// the walk put a foot on it.
pub fn footsteps_csv(scenario: &Scenario, result: &WalkResult) -> String {
    let used = used_footholds(result);
    let mut s = String::from(
        "index,x,y,z,side,step_time_s,double_support_ratio,com_height_m,segment,taken\n",
    );
    for f in &scenario.footholds {
        let seg = f
            .origin
            .segment
            .map(|i| format!("steps[{i}]"))
            .unwrap_or_else(|| "start".into());
        let _ = writeln!(
            s,
            "{},{:.6},{:.6},{:.6},{},{:.3},{:.3},{:.6},{},{}",
            f.index,
            f.position[0],
            f.position[1],
            f.position[2],
            f.side.name(),
            f.timing.step_time_s,
            f.timing.double_support_ratio,
            f.com_height_m,
            seg,
            u8::from(f.index < used)
        );
    }
    s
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
pub fn plans_csv(result: &WalkResult) -> String {
    let mut s = String::from(
        "cycle,start_s,step_time_s,final,outcome,prev_x,prev_y,prev_z,cur_x,cur_y,cur_z,next_x,next_y,next_z,\
violation_max_grid,violation_max_dense,cop_outside_support_max_m,desired_point_error_max_m\n",
    );
    for p in &result.summary.plan_details {
        let _ = write!(
            s,
            "{},{:.3},{:.3},{},{}",
            p.cycle, p.start_s, p.step_time_s, p.final_plan, p.outcome
        );
        for v in p.footholds.iter().flatten() {
            let _ = write!(s, ",{v:.6}");
        }
        let _ = writeln!(
            s,
            ",{:.3e},{:.3e},{:.3e},{:.3e}",
            p.violation_max_grid,
            p.violation_max_dense,
            p.cop_outside_support_max_m,
            p.desired_point_error_max_m
        );
    }
    s
}
