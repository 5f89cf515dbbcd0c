//! The `index.html` of every command's `--out` directory ([`super::html`]): what each page
//! shows, built from the run's own results.
//!
//! The criteria are those of docs/method.md section 11 ([`PLAN_CRITERIA`]).

use crate::apps::html::{Check, Criterion, Page};
use crate::apps::paper::paper_numbers;
use crate::baselines::Method;
use crate::model::footholds::Task;
use crate::plan::Plan;
use crate::walk::{Scenario, WalkResult};

/// Thresholds of docs/method.md section 11.
pub struct Criteria {
    /// Largest desired-point position error (m), the paper's Table II.
    pub desired_point_m: f64,
    /// Largest row violation at the rows' own times (row units).
    pub violation_grid: f64,
    /// Largest row violation on the 1 ms grid (row units): the planner's verification.
    pub violation_dense: f64,
    /// CoM speed at 2T (m/s): passive safety.
    pub final_speed_mps: f64,
    /// Implied CoP outside the support polygon (m).
    pub cop_outside_m: f64,
}

/// The criteria every plan is judged by.
pub const PLAN_CRITERIA: Criteria = Criteria {
    desired_point_m: 3e-3,
    violation_grid: 1e-9,
    violation_dense: 1e-6,
    final_speed_mps: 1e-3,
    cop_outside_m: 5e-3,
};

fn e3(v: f64) -> String {
    format!("{v:.3e}")
}

/// The criteria rows of a plan (with the paper's numbers of `task`, if any).
pub fn plan_criteria(plan: &Plan, task: Option<Task>) -> Vec<Criterion> {
    let r = &plan.report;
    let c = &PLAN_CRITERIA;
    let paper = task.map(|t| paper_numbers(Method::LcKmp, t));
    let v = r.final_velocity_mps;
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let d = &r.dcm_error_second_step_m;
    let mut rows = vec![
        Criterion::new(
            "verified on the 1 ms grid",
            r.verified.to_string(),
            "true",
            Check::of(r.verified),
        ),
        Criterion::new(
            "largest desired-point error (t = 0, T/2, T, 2T)",
            format!("{} m", e3(r.desired_point_error_max_m)),
            format!("< {} m (Table II)", e3(c.desired_point_m)),
            Check::of(r.desired_point_error_max_m < c.desired_point_m),
        )
        .paper(
            paper
                .and_then(|p| p.desired_point_error_max_m)
                .map(|x| format!("{} m", e3(x)))
                .unwrap_or_default(),
        ),
        Criterion::new(
            "worst row violation at the rows' times",
            e3(r.violation_max_grid),
            format!("<= {}", e3(c.violation_grid)),
            Check::of(r.violation_max_grid <= c.violation_grid),
        ),
        Criterion::new(
            "worst row violation on the 1 ms grid",
            e3(r.violation_max_dense),
            format!("<= {} (verification)", e3(c.violation_dense)),
            Check::of(r.violation_max_dense <= c.violation_dense),
        ),
        Criterion::new(
            "CoM speed at 2T (passive safety)",
            format!("{} m/s", e3(speed)),
            format!("< {} m/s", e3(c.final_speed_mps)),
            Check::of(speed < c.final_speed_mps),
        ),
        Criterion::new(
            "implied CoP outside the support (eq. 7, true ω)",
            format!("{} m", e3(r.cop_outside_support_max_m)),
            format!("<= {} m", e3(c.cop_outside_m)),
            Check::of(r.cop_outside_support_max_m <= c.cop_outside_m),
        ),
    ];
    for (k, what) in ["max", "mean"].iter().enumerate() {
        for (a, axis) in ["x", "y"].iter().enumerate() {
            let ours = if k == 0 { d.max[a] } else { d.mean[a] };
            let p = paper.and_then(|p| if k == 0 { p.dcm_max_m } else { p.dcm_mean_m });
            rows.push(
                Criterion::new(
                    format!("DCM error over the 2nd step, {what} {axis} (Tables III/IV)"),
                    format!("{ours:.4} m"),
                    "compared with the paper",
                    Check::Info,
                )
                .paper(p.map(|p| format!("{:.4} m", p[a])).unwrap_or_default()),
            );
        }
    }
    rows
}

/// The page of `safegait plan --out`: `inputs` (name, value) as the command gives them,
/// the criteria, the warnings, the desired-point errors, the active rows, the figures and
/// the files.
pub fn plan_page(
    plan: &Plan,
    task: Option<Task>,
    inputs: Vec<(String, String)>,
    figures: &[(String, String)],
    files: Vec<(String, String)>,
) -> String {
    let r = &plan.report;
    let mut p = Page::new(match task {
        Some(t) => format!("safegait plan — {}", t.name()),
        None => "safegait plan — footholds file".to_string(),
    });
    p.heading("Inputs and settings").key_values(inputs);
    let f = &plan.footholds;
    let fh = |v: &nalgebra::Vector3<f64>| format!("{:.4}", v.x);
    p.table(
        vec![
            "foothold".into(),
            "x (m)".into(),
            "y (m)".into(),
            "z (m)".into(),
        ],
        [
            ("previous", f.previous),
            ("current (support)", f.current),
            ("next", f.next),
        ]
        .iter()
        .map(|(n, v)| {
            vec![
                n.to_string(),
                fh(v),
                format!("{:.4}", v.y),
                format!("{:.4}", v.z),
            ]
        })
        .collect(),
    );
    p.heading("Measured against the criteria")
        .criteria(plan_criteria(plan, task));
    if r.warnings.is_empty() {
        p.paragraph("No warnings.");
    } else {
        p.paragraph("Warnings:");
        p.pre(join_lines(&r.warnings));
    }
    p.heading("Desired points");
    let names = ["t = 0", "t = T/2", "t = T", "t = 2T"];
    p.table(
        vec![
            "point".into(),
            "t (s)".into(),
            "desired x, y, z (m)".into(),
            "error x (m)".into(),
            "error y (m)".into(),
            "error z (m)".into(),
        ],
        (0..4)
            .map(|k| {
                let d = &plan.desired[k];
                let e = r.desired_point_errors_m[k];
                vec![
                    names[k].to_string(),
                    format!("{:.3}", d.t),
                    [d.eta[0], d.eta[1], d.eta[2]]
                        .map(|v| crate::util::table::fixed(v, 4))
                        .join(", "),
                    e3(e[0]),
                    e3(e[1]),
                    e3(e[2]),
                ]
            })
            .collect(),
    );
    p.heading("Active rows at the solution");
    if r.active_constraints.is_empty() {
        p.paragraph("None: the plan is the unconstrained imitation.");
    } else {
        p.pre(join_lines(&r.active_constraints));
    }
    p.paragraph(format!(
        "QP: {} variables, {} rows, {} active, {} rounds, {} iterations; plan {:.2} ms, learn {:.0} ms.",
        r.qp.variables,
        r.qp.rows,
        r.qp.active,
        r.qp.rounds,
        r.qp.iterations,
        r.timing_ms.plan,
        r.timing_ms.learn
    ));
    add_figures(&mut p, figures);
    p.heading("Files").files(files);
    p.render()
}

fn add_figures(p: &mut Page, figures: &[(String, String)]) {
    if figures.is_empty() {
        return;
    }
    p.heading("Figures");
    for (name, svg) in figures {
        p.figure(name.clone(), svg.clone());
    }
}

/// The criteria rows of a walk.
pub fn walk_criteria(result: &WalkResult) -> Vec<Criterion> {
    let s = &result.summary;
    let c = &PLAN_CRITERIA;
    vec![
        Criterion::new("fell", s.fell.to_string(), "false", Check::of(!s.fell)),
        Criterion::new(
            "stopped on one foot",
            match s.stop_time_s {
                Some(t) => format!("true, at t = {t:.3} s"),
                None => "false".into(),
            },
            "true",
            Check::of(s.stopped),
        ),
        Criterion::new(
            "worst row violation at the rows' times (every plan)",
            e3(s.violation_max_grid),
            format!("<= {}", e3(c.violation_grid)),
            Check::of(s.violation_max_grid <= c.violation_grid),
        ),
        Criterion::new(
            "worst row violation on the 1 ms grid (every plan)",
            e3(s.violation_max_dense),
            format!("<= {}", e3(c.violation_dense)),
            Check::of(s.violation_max_dense <= c.violation_dense),
        ),
        Criterion::new(
            "implied CoP outside the support (every plan)",
            format!("{} m", e3(s.cop_outside_support_max_m)),
            format!("<= {} m", e3(c.cop_outside_m)),
            Check::of(s.cop_outside_support_max_m <= c.cop_outside_m),
        ),
        Criterion::new(
            "largest desired-point error (every plan)",
            format!("{} m", e3(s.desired_point_error_max_m)),
            format!("< {} m", e3(c.desired_point_m)),
            Check::of(s.desired_point_error_max_m < c.desired_point_m),
        ),
        Criterion::new(
            "CoM speed at the end",
            format!("{} m/s", e3(s.final_speed_mps)),
            "—",
            Check::Info,
        ),
        Criterion::new(
            "CoM tracking error, max",
            format!("{} m", e3(s.com_tracking_error_max_m)),
            "—",
            Check::Info,
        ),
        Criterion::new(
            "simulated DCM outside the plan's bounds, max",
            format!("{} m", e3(s.dcm_outside_plan_bounds_max_m)),
            "—",
            Check::Info,
        ),
        Criterion::new(
            "plan time, median / max",
            format!("{:.2} / {:.2} ms", s.plan_ms.median, s.plan_ms.max),
            "—",
            Check::Info,
        ),
    ]
}

/// The page of `safegait walk --out`.
pub fn walk_page(
    scenario: &Scenario,
    result: &WalkResult,
    inputs: Vec<(String, String)>,
    figures: &[(String, String)],
    files: Vec<(String, String)>,
) -> String {
    let s = &result.summary;
    let mut p = Page::new(format!("safegait walk — {}", scenario.name));
    p.paragraph(scenario.description.clone());
    let mut kv = inputs;
    kv.extend([
        ("robot".to_string(), s.robot.clone()),
        ("generator".into(), s.generator.clone()),
        ("formulation".into(), s.formulation.clone()),
        ("mode".into(), s.mode.name().replace('_', " ")),
        ("footholds".into(), scenario.footholds.len().to_string()),
        (
            "skills".into(),
            format!("{} (learned in {:.0} ms)", s.skills, s.learn_ms),
        ),
        (
            "mass".into(),
            s.mass_kg
                .map(|m| format!("{m} kg"))
                .unwrap_or_else(|| "—".into()),
        ),
    ]);
    p.heading("Inputs and settings").key_values(kv);
    p.heading("Measured against the criteria")
        .criteria(walk_criteria(result));
    p.paragraph(format!(
        "{} touchdowns, {} plans, {:.3} s simulated.",
        s.steps, s.plans, s.duration_s
    ));
    if !s.pushes.is_empty() {
        p.heading("Pushes");
        p.table(
            vec![
                "t (s)".into(),
                "direction".into(),
                "Δv x (m/s)".into(),
                "Δv y (m/s)".into(),
                "impulse (N s)".into(),
            ],
            s.pushes
                .iter()
                .map(|q| {
                    vec![
                        format!("{:.3}", q.time_s),
                        q.direction.clone(),
                        format!("{:.3}", q.delta_v_mps[0]),
                        format!("{:.3}", q.delta_v_mps[1]),
                        q.impulse_ns.map(|j| format!("{j}")).unwrap_or("—".into()),
                    ]
                })
                .collect(),
        );
    }
    if !s.replan_events.is_empty() {
        p.heading("Replan events");
        p.table(
            vec![
                "cycle".into(),
                "t (s)".into(),
                "kind".into(),
                "message".into(),
            ],
            s.replan_events
                .iter()
                .map(|e| {
                    vec![
                        e.cycle.to_string(),
                        format!("{:.3}", e.time_s),
                        e.kind.clone(),
                        e.message.clone(),
                    ]
                })
                .collect(),
        );
    }
    p.heading("Plans");
    p.table(
        vec![
            "cycle".into(),
            "start (s)".into(),
            "T (s)".into(),
            "outcome".into(),
            "violation 1 ms".into(),
            "CoP outside (m)".into(),
            "desired-point error (m)".into(),
            "plan (ms)".into(),
        ],
        s.plan_details
            .iter()
            .map(|d| {
                vec![
                    d.cycle.to_string(),
                    format!("{:.3}", d.start_s),
                    format!("{:.3}", d.step_time_s),
                    if d.final_plan {
                        format!("{} (final)", d.outcome)
                    } else {
                        d.outcome.clone()
                    },
                    e3(d.violation_max_dense),
                    e3(d.cop_outside_support_max_m),
                    e3(d.desired_point_error_max_m),
                    format!("{:.2}", d.plan_ms),
                ]
            })
            .collect(),
    );
    add_figures(&mut p, figures);
    p.heading("Files").files(files);
    p.render()
}

/// A page made of a Markdown report (`compare`, `compare --walk`): inputs, the report,
/// the figures and the files.
pub fn markdown_page(
    title: &str,
    inputs: Vec<(String, String)>,
    markdown: &str,
    figures: &[(String, String)],
    files: Vec<(String, String)>,
) -> String {
    let mut p = Page::new(title);
    p.heading("Inputs and settings").key_values(inputs);
    p.heading("Results").markdown(markdown);
    add_figures(&mut p, figures);
    p.heading("Files").files(files);
    p.render()
}

/// A generic page: inputs, one table with a heading, the figures and the files.
pub fn table_page(
    title: &str,
    inputs: Vec<(String, String)>,
    tables: Vec<(String, Vec<String>, Vec<Vec<String>>)>,
    figures: &[(String, String)],
    files: Vec<(String, String)>,
) -> String {
    let mut p = Page::new(title);
    p.heading("Inputs and settings").key_values(inputs);
    for (h, head, rows) in tables {
        p.heading(h).table(head, rows);
    }
    add_figures(&mut p, figures);
    p.heading("Files").files(files);
    p.render()
}

/// `demos.svg` of `safegait demos --out` and `demos import`: every demonstration's CoM
/// position x, y, z against time in the canonical frame (right support foot at the origin).
pub fn demo_set_figure(set: &crate::demos::DemoSet) -> Result<String, crate::error::Error> {
    use crate::apps::report::figure::{Dash, Figure, Panel, Stroke};
    use crate::apps::report::style::{self, alpha};
    let mut panels = Vec::new();
    for (a, axis) in ["x", "y", "z"].iter().enumerate() {
        let mut p = Panel::new(format!("CoM {axis}"), "t (s)", format!("c_{axis} (m)"));
        let ph = set.step_time_s;
        p.x_span(
            "",
            ph - 0.1 * ph,
            ph + 0.1 * ph,
            style::double_support_fill(),
        );
        for d in &set.demos {
            p.line(
                "demonstrations",
                d.t.iter().zip(&d.eta).map(|(&t, e)| (t, e[a])).collect(),
                Stroke::new(alpha(style::DEMO, 0.8), 1, Dash::Solid),
            );
        }
        panels.push(p);
    }
    let mut f = Figure::new(
        "Demonstrations — canonical frame (right support foot dⁱ at the origin), cf. Fig. 7",
        1500,
        560,
    );
    f.subtitle(format!(
        "{} demonstrations of {}, T = {:.3} s, each over [0, 2T]",
        set.demos.len(),
        set.source_robot,
        set.step_time_s
    ));
    f.row(1.0, panels);
    f.render()
}

/// Items one per line, as their text.
fn join_lines<T: std::fmt::Display>(items: &[T]) -> String {
    items
        .iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join("\n")
}
