//! The baselines in the walking simulation (paper Section VII-E2, Fig. 16): the brake and
//! robust tasks walked by LQR-DCM, NMPC, the vanilla LMPC and LC-KMP in the same scenario.
//!
//! [`compare_walks`] walks each scenario (closed loop) once per method — every method as a
//! [`Generator`](crate::plan::Generator) per step timing in a [`GeneratorSet`] — and
//! tabulates fell, stopped, final speed, the runner's violation measures, the implied CoP
//! outside the support and the median plan time ([`WalkComparison::markdown`],
//! [`WalkComparison::json`]). On a scenario with a push (the robust task) it also bisects
//! the largest push of the same time and direction each method survives: "less robust"
//! measured, not only fell/stopped at the scenario's one push.

use serde::Serialize;

use crate::baselines::{BaselineError, Method, build_baseline};
use crate::learn::LearnError;
use crate::model::InputError;
use crate::walk::sweep::{SweepSettings, sweep_direction};
use crate::walk::{GeneratorSet, Mode, Scenario, WalkError, WalkSummary};

/// The methods of the walking comparison, in table order: the three of Section VII-E2
/// (Fig. 16: LQR-DCM \[30\], NMPC, LC-KMP) and the vanilla LMPC \[43\]. The paper's Fig. 16
/// NMPC is ref. \[47\], "the safety constraints were ignored"; ours ([`Nmpc`](crate::baselines::Nmpc)) is the
/// improved NMPC \[44\] of Section VII-C with the terminal conditions (36), (41), (44), so
/// the vanilla LMPC — the same MPC family with no terminal (safety) condition — stands in
/// for an MPC without safety constraints.
pub const WALK_METHODS: [Method; 4] = [
    Method::LqrDcm,
    Method::NmpcSqp,
    Method::VanillaLmpc,
    Method::LcKmp,
];

/// The scenarios of the walking comparison: the brake task and the robust task.
pub const WALK_SCENARIOS: [&str; 2] = ["coman-brake", "coman-push"];

/// Why a walking comparison could not run.
#[derive(Debug, thiserror::Error)]
pub enum WalkCompareError {
    /// A scenario name or file is invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// Learning LC-KMP's skills failed.
    #[error("learning the skill: {0}")]
    Learn(LearnError),
    /// Building a baseline failed.
    #[error(transparent)]
    Baseline(#[from] BaselineError),
    /// The walk could not run.
    #[error(transparent)]
    Walk(#[from] WalkError),
}

// The message holds its cause's: no `source`, so that a report of the whole chain says it
// once.
impl From<LearnError> for WalkCompareError {
    fn from(e: LearnError) -> Self {
        WalkCompareError::Learn(e)
    }
}

/// The generators of `method` for `scenario`: LC-KMP's skills (learned here) or one
/// baseline instance per step timing.
pub fn walking_generators(
    method: Method,
    scenario: &Scenario,
) -> Result<GeneratorSet, WalkCompareError> {
    Ok(match method {
        Method::LcKmp => GeneratorSet::lc_kmp(scenario)?,
        m => GeneratorSet::build(scenario, m.key(), |robot| {
            build_baseline(m, robot).map_err(|e| WalkError::Generator(e.to_string()))
        })?,
    })
}

/// One method's walk of one scenario, as tabulated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WalkRow {
    /// The method.
    pub method: Method,
    /// The method's label (with the paper's reference).
    pub label: String,
    /// The robot fell (the runner's fall check).
    pub fell: bool,
    /// Time of the fall (s).
    pub fall_time_s: Option<f64>,
    /// Why it fell.
    pub fall_reason: Option<String>,
    /// The robot stopped on one foot (the runner's stop check).
    pub stopped: bool,
    /// Time of the stop (s).
    pub stop_time_s: Option<f64>,
    /// CoM speed at the end (m/s).
    pub final_speed_mps: f64,
    /// Largest row violation at the reference times over the executed plans (runner's check).
    pub violation_max_grid: f64,
    /// Largest row violation on the 1 ms grid over the executed plans (runner's check).
    pub violation_max_dense: f64,
    /// Largest distance of a plan's implied CoP (eq. 7) outside its support (m).
    pub cop_outside_support_max_m: f64,
    /// Median plan time (ms).
    pub plan_ms_median: f64,
    /// Plans executed.
    pub plans: usize,
    /// Cycles whose planning failed (the previous plan was continued).
    pub failed_replans: usize,
    /// Cycles planned from a state LC-KMP could not keep (closest safe plan executed).
    pub not_capturable: usize,
    /// Simulated time (s).
    pub duration_s: f64,
    /// The walk could not start (its first plan failed): the message. Then nothing else
    /// of the row was measured (`fell` and `stopped` are false).
    pub first_plan_error: Option<String>,
    /// Scenarios with a push: the largest impulse of that push (same time and direction)
    /// the method survives (N s, [`push_sweep_settings`]).
    #[serde(rename = "largest_push_survived_Ns")]
    pub largest_push_survived_ns: Option<f64>,
    /// The smallest impulse that failed (N s); `None` if 40 N s was survived.
    #[serde(rename = "smallest_push_failed_Ns")]
    pub smallest_push_failed_ns: Option<f64>,
}

impl WalkRow {
    /// The row of a finished walk.
    pub fn from_summary(method: Method, s: &WalkSummary) -> WalkRow {
        WalkRow {
            method,
            label: method.label().to_string(),
            fell: s.fell,
            fall_time_s: s.fall_time_s,
            fall_reason: s.fall_reason.clone(),
            stopped: s.stopped,
            stop_time_s: s.stop_time_s,
            final_speed_mps: s.final_speed_mps,
            violation_max_grid: s.violation_max_grid,
            violation_max_dense: s.violation_max_dense,
            cop_outside_support_max_m: s.cop_outside_support_max_m,
            plan_ms_median: s.plan_ms.median,
            plans: s.plans,
            failed_replans: s
                .replan_events
                .iter()
                .filter(|e| e.kind == "failed")
                .count(),
            not_capturable: s.not_capturable,
            duration_s: s.duration_s,
            first_plan_error: None,
            largest_push_survived_ns: None,
            smallest_push_failed_ns: None,
        }
    }

    fn no_walk(method: Method, message: String) -> WalkRow {
        WalkRow {
            method,
            label: method.label().to_string(),
            fell: false,
            fall_time_s: None,
            fall_reason: None,
            stopped: false,
            stop_time_s: None,
            final_speed_mps: f64::NAN,
            violation_max_grid: f64::NAN,
            violation_max_dense: f64::NAN,
            cop_outside_support_max_m: f64::NAN,
            plan_ms_median: f64::NAN,
            plans: 0,
            failed_replans: 0,
            not_capturable: 0,
            duration_s: 0.0,
            first_plan_error: Some(message),
            largest_push_survived_ns: None,
            smallest_push_failed_ns: None,
        }
    }
}

/// One scenario's table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioWalks {
    /// Scenario name.
    pub scenario: String,
    /// Its description.
    pub description: String,
    /// One row per method, in [`WALK_METHODS`] order.
    pub rows: Vec<WalkRow>,
}

/// The walking comparison (Section VII-E2, Fig. 16).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WalkComparison {
    /// Closed or open loop.
    pub mode: Mode,
    /// One table per scenario.
    pub scenarios: Vec<ScenarioWalks>,
    /// Every tick of every walk, when recorded ([`compare_walks_recorded`]).
    #[serde(skip)]
    pub walks: Vec<RecordedWalk>,
}

/// The ticks of one method's walk of one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedWalk {
    /// Scenario name.
    pub scenario: String,
    /// The method.
    pub method: Method,
    /// Every tick of the walk (1 kHz).
    pub samples: Vec<crate::walk::Sample>,
    /// Push times (s).
    pub pushes: Vec<f64>,
    /// Brake time (s).
    pub brake_s: Option<f64>,
}

/// Walk `scenario` with `method` in `mode` (skills learned / baselines built here).
/// `Ok(Err(message))`: the walk could not start because its first plan failed.
pub fn walk_method(
    method: Method,
    scenario: &Scenario,
    mode: Mode,
    record: bool,
) -> Result<Result<crate::walk::WalkResult, String>, WalkCompareError> {
    let generator = walking_generators(method, scenario)?;
    match crate::walk::walk_with(scenario, &generator, mode, record) {
        Ok(r) => Ok(Ok(r)),
        Err(WalkError::FirstPlan(e)) => Ok(Err(e.to_string())),
        Err(e) => Err(e.into()),
    }
}

/// The robustness probe of [`compare_walks`]: on a scenario with a push, the largest
/// impulse of the scenario's first push (same time, same direction) each method survives,
/// by the bisection of [`crate::walk::sweep`] (doubling from 2 N s up to 40 N s, then
/// halving to a 0.25 N s bracket). The bisection alone, without checks below it: every
/// method walks with its footholds and timing fixed here, where a larger push does not
/// find a recovery a smaller one missed.
pub fn push_sweep_settings(time_s: f64) -> SweepSettings {
    SweepSettings {
        time_s,
        initial_ns: 2.0,
        max_ns: 40.0,
        tolerance_ns: 0.25,
        checks: 0,
    }
}

/// Walk every scenario with every method of `methods` (closed or open loop); on a
/// scenario with a push also find the largest push of that kind each method survives
/// ([`push_sweep_settings`]).
pub fn compare_walks(
    scenarios: &[Scenario],
    methods: &[Method],
    mode: Mode,
) -> Result<WalkComparison, WalkCompareError> {
    compare_walks_recorded(scenarios, methods, mode, false, &mut |_, _| {})
}

/// [`compare_walks`], keeping every tick of every walk when `record` (for
/// `compare --walk --out`: the trajectories and the Fig. 16-like figure), and calling
/// `progress(done, total)` after every walk (and its push sweep).
pub fn compare_walks_recorded(
    scenarios: &[Scenario],
    methods: &[Method],
    mode: Mode,
    record: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<WalkComparison, WalkCompareError> {
    let mut out = Vec::with_capacity(scenarios.len());
    let mut walks = Vec::new();
    let total = scenarios.len() * methods.len();
    let mut done = 0;
    progress(0, total);
    for scenario in scenarios {
        // The paper's Fig. 16 tasks, with the footholds fixed for every method: push
        // recovery (docs/method.md section 15) would also move the feet of a method whose
        // own plans are not capturable, which is what the comparison measures.
        let mut fixed = scenario.clone();
        fixed.step_adjustment.enabled = false;
        let scenario = &fixed;
        let mut rows = Vec::with_capacity(methods.len());
        for &method in methods {
            let generator = walking_generators(method, scenario)?;
            let mut row = match crate::walk::walk_with(scenario, &generator, mode, record) {
                Ok(r) => {
                    if record {
                        walks.push(RecordedWalk {
                            scenario: scenario.name.clone(),
                            method,
                            pushes: r.summary.pushes.iter().map(|p| p.time_s).collect(),
                            brake_s: r.summary.brake_time_s,
                            samples: r.samples,
                        });
                    }
                    WalkRow::from_summary(method, &r.summary)
                }
                Err(WalkError::FirstPlan(e)) => WalkRow::no_walk(method, e.to_string()),
                Err(e) => return Err(e.into()),
            };
            if let Some(push) = scenario.pushes.first()
                && row.first_plan_error.is_none()
            {
                let sweep = sweep_direction(
                    scenario,
                    &generator,
                    mode,
                    push.direction,
                    &push_sweep_settings(push.time_s),
                    &mut |_| {},
                )?;
                row.largest_push_survived_ns = Some(sweep.largest_survived_ns);
                row.smallest_push_failed_ns = sweep.smallest_failed_ns;
            }
            rows.push(row);
            done += 1;
            progress(done, total);
        }
        out.push(ScenarioWalks {
            scenario: scenario.name.clone(),
            description: scenario.description.clone(),
            rows,
        });
    }
    Ok(WalkComparison {
        mode,
        scenarios: out,
        walks,
    })
}

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

impl WalkComparison {
    /// One Markdown table per scenario.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        for sc in &self.scenarios {
            s += &format!(
                "### {} ({}, {})\n\n",
                sc.scenario,
                sc.description,
                self.mode.name().replace('_', " ")
            );
            s += "| method | fell | stopped | final speed (m/s) | violation max grid / dense | CoP outside support (m) | plan ms (median) | notes |\n";
            s += "|---|---|---|---|---|---|---|---|\n";
            for r in &sc.rows {
                let mut notes = Vec::new();
                if let Some(e) = &r.first_plan_error {
                    notes.push(format!("no walk: the first plan failed: {e}"));
                }
                if r.fell {
                    notes.push(format!(
                        "fell at {:.3} s: {}",
                        r.fall_time_s.unwrap_or(f64::NAN),
                        r.fall_reason.as_deref().unwrap_or("?")
                    ));
                } else if r.stopped {
                    notes.push(format!(
                        "stopped at {:.3} s",
                        r.stop_time_s.unwrap_or(f64::NAN)
                    ));
                } else if r.first_plan_error.is_none() {
                    notes.push(format!("neither fell nor stopped by {:.3} s", r.duration_s));
                }
                if let Some(j) = r.largest_push_survived_ns {
                    notes.push(match r.smallest_push_failed_ns {
                        Some(f) if f <= 0.0 => {
                            "push sweep: fails even without the push".to_string()
                        }
                        Some(f) => format!(
                            "largest push of this kind survived {j:.2} N s (fails at {f:.2} N s)"
                        ),
                        None => format!("survives pushes of this kind up to {j:.2} N s"),
                    });
                }
                if r.failed_replans > 0 {
                    notes.push(format!("{} failed replans", r.failed_replans));
                }
                if r.not_capturable > 0 {
                    notes.push(format!("{} not-capturable cycles", r.not_capturable));
                }
                s += &format!(
                    "| {} | {} | {} | {:.2e} | {:.2e} / {:.2e} | {:.2e} | {:.2} | {} |\n",
                    r.label,
                    yes_no(r.fell),
                    yes_no(r.stopped),
                    r.final_speed_mps,
                    r.violation_max_grid,
                    r.violation_max_dense,
                    r.cop_outside_support_max_m,
                    r.plan_ms_median,
                    notes.join("; ")
                );
            }
            s += "\n";
        }
        s
    }

    /// `{"mode": ..., "scenarios": {"coman-brake": {"lqr_dcm": {...}, "nmpc_sqp": {...},
    /// "lc_kmp": {...}}, ...}}`; non-finite numbers are `null`.
    pub fn json(&self) -> serde_json::Value {
        let mut scenarios = serde_json::Map::new();
        for sc in &self.scenarios {
            let mut methods = serde_json::Map::new();
            for r in &sc.rows {
                methods.insert(
                    r.method.key().to_string(),
                    serde_json::to_value(r).unwrap_or(serde_json::Value::Null),
                );
            }
            scenarios.insert(sc.scenario.clone(), serde_json::Value::Object(methods));
        }
        serde_json::json!({
            "mode": self.mode.name(),
            "methods": WALK_METHODS.map(|m| m.key()),
            "scenarios": scenarios,
        })
    }
}

impl WalkComparison {
    /// `walk_trajectories.csv`: every tick of every recorded walk in long format: the
    /// scenario, the method key, t, the phase, the simulated CoM state, the simulated and
    /// planned DCM, the plan's DCM bounds and the applied CoP (world frame).
    pub fn trajectories_csv(&self) -> String {
        use crate::util::table::{Cell, CsvText, ETA_UNITS, f, s};
        let mut cols: Vec<(&str, &str)> = vec![
            ("scenario", "-"),
            ("method", "-"),
            ("t", "s"),
            ("phase", "-"),
        ];
        cols.extend(ETA_UNITS);
        cols.extend([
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
        ]);
        let mut out = CsvText::new(&cols);
        let mut row: Vec<Cell> = Vec::with_capacity(cols.len());
        for w in &self.walks {
            for x in &w.samples {
                row.clear();
                row.push(s(w.scenario.clone()));
                row.push(s(w.method.key()));
                row.push(f(x.t, 3));
                row.push(s(x.phase));
                row.extend(x.eta.iter().map(|v| f(*v, 6)));
                row.extend(
                    x.dcm
                        .iter()
                        .chain(&x.dcm_ref)
                        .chain(x.dcm_bounds.iter().flatten())
                        .chain(&x.cop)
                        .map(|v| f(*v, 6)),
                );
                out.row(&row);
            }
        }
        out.finish()
    }

    /// A figure like the paper's Fig. 16: the simulated CoM x, y, z of every method against
    /// time, one row per scenario, pushes and the brake marked (needs recorded walks).
    pub fn fig16(&self) -> Result<String, crate::error::Error> {
        use crate::apps::report::figure::{Dash, Figure, Panel, Stroke};
        use crate::apps::report::style::{self, opaque};
        let mut fig = Figure::new(
            "Simulated CoM trajectories of the walking comparison — cf. Fig. 16",
            1500,
            (380 * self.scenarios.len().max(1) + 140) as u32,
        );
        fig.subtitle(format!(
            "{} · world frame · one line per method every 10 ms; black lines: push (solid), brake (dashed)",
            self.mode.name().replace('_', " ")
        ));
        for sc in &self.scenarios {
            let mut panels = Vec::new();
            for (a, axis) in ["x", "y", "z"].iter().enumerate() {
                let mut p = Panel::new(
                    format!("{}: CoM {axis}", sc.scenario),
                    "t (s)",
                    format!("c_{axis} (m)"),
                );
                let mut marked = false;
                for w in self.walks.iter().filter(|w| w.scenario == sc.scenario) {
                    if !marked {
                        marked = true;
                        for &t in &w.pushes {
                            p.vline("push", t, style::push_line());
                        }
                        if let Some(t) = w.brake_s {
                            p.vline("brake", t, style::push_line().with_dash(Dash::Dashed));
                        }
                    }
                    let width = if w.method == Method::LcKmp { 3 } else { 2 };
                    p.line(
                        w.method.label(),
                        w.samples
                            .iter()
                            .step_by(10)
                            .map(|x| (x.t, x.eta[a]))
                            .collect(),
                        Stroke::new(
                            opaque(crate::apps::compare::method_color(w.method)),
                            width,
                            Dash::Solid,
                        ),
                    );
                }
                panels.push(p);
            }
            fig.row(1.0, panels);
        }
        fig.render()
    }
}
