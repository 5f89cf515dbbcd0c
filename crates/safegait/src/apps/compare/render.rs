//! The comparison as `safegait compare` writes it: JSON, Markdown and CSV.

use std::fmt::Write as _;

use serde_json::{Value, json};

use crate::util::table::{Cell, CsvText, f, s};

use crate::baselines::Method;
use crate::baselines::mpc::RowStrategy;
use crate::model::Task;

use super::{Comparison, MethodResult, f4, paper_numbers};

impl Comparison {
    /// The JSON object of `safegait compare --json`: one entry per method under its name.
    pub fn json(&self) -> Value {
        let mut obj = serde_json::Map::new();
        obj.insert("task".into(), json!(self.task.name()));
        obj.insert("robot".into(), json!(self.robot.name));
        let f = &self.footholds;
        obj.insert(
            "footholds".into(),
            json!({
                "previous": [f.previous.x, f.previous.y, f.previous.z],
                "current": [f.current.x, f.current.y, f.current.z],
                "next": [f.next.x, f.next.y, f.next.z],
                "support": f.support.name(),
            }),
        );
        obj.insert("horizon_s".into(), json!(2.0 * self.robot.step_time_s));
        obj.insert("interval_s".into(), json!(0.025));
        obj.insert("runs".into(), json!(self.runs));
        obj.insert("lc_kmp_learn_ms".into(), json!(self.lc_kmp_learn_ms));
        obj.insert("row_strategy".into(), json!(self.row_strategy));
        obj.insert(
            "lc_kmp_paper_formulation".into(),
            json!(self.lc_kmp_paper_formulation),
        );
        for r in &self.results {
            let mut m = serde_json::Map::new();
            m.insert("label".into(), json!(r.method.label()));
            m.insert("solver".into(), json!(r.method.solver()));
            m.insert("error".into(), json!(r.error));
            if let Some(e) = &r.evaluation {
                m.insert("safe".into(), json!(e.safety.zero_step_capturable));
                m.insert("safety".into(), json!(e.safety));
                m.insert(
                    "dcm_error_second_step_m".into(),
                    json!(e.dcm_error_second_step_m),
                );
                m.insert("desired_dcm_m".into(), json!(e.desired_dcm_m));
                m.insert("final_velocity_mps".into(), json!(e.final_velocity_mps));
                m.insert("final_com_offset_m".into(), json!(e.final_com_offset_m));
                m.insert(
                    "cop_outside_support_max_m".into(),
                    json!(e.cop_outside_support_max_m),
                );
                m.insert(
                    "omega_range_per_s".into(),
                    json!([e.omega_min, e.omega_max]),
                );
            }
            m.insert("time_ms".into(), json!(r.timing));
            m.insert(
                "time_ratio_to_lc_kmp".into(),
                json!(self.time_ratio(r.method)),
            );
            if r.method == Method::LcKmp {
                m.insert("time_mode".into(), json!("cold"));
                m.insert("time_warm_ms".into(), json!(self.lc_kmp_warm));
                m.insert("time_stages_ms".into(), json!(self.lc_kmp_stages_ms));
            }
            m.insert("stats".into(), json!(r.stats));
            m.insert("paper".into(), json!(r.paper));
            obj.insert(r.method.key().into(), Value::Object(m));
        }
        obj.insert("claims".into(), json!(self.claims()));
        Value::Object(obj)
    }

    /// The Markdown report: a table like Tables III-V with the paper's numbers beside ours,
    /// and the claims.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let task_desc = match self.task {
            Task::Task1 => "flat, constant height 0.61 m, step length 0.15 m",
            Task::Task2 => "step lengths 0.25 then 0.20 m, step heights +0.07 then -0.07 m",
        };
        let _ = writeln!(
            s,
            "### {} ({task_desc}) — {}, horizon {:.2} s, interval 0.025 s, {} timed runs per method\n",
            self.task.name(),
            self.robot.name,
            2.0 * self.robot.step_time_s,
            self.runs
        );
        let _ = writeln!(
            s,
            "DCM errors `|xi - d^(i+1)|` over the second step [T, 2T] (m), ours (paper Tables III/IV); time per plan in ms (paper Table V in s, MATLAB quadprog).\n"
        );
        let _ = writeln!(
            s,
            "| Method | Solver | Safety: zero-step at 2nd step (paper) | worst violation (m) | max x | max y | mean x | mean y | time per plan (ms) median [min-max] | ratio to LC-KMP (paper) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        let lc_paper = paper_numbers(Method::LcKmp, self.task).time_s;
        for r in &self.results {
            let p = r.paper;
            let paper_safe = match p.safety {
                Some(true) => " (yes)",
                Some(false) => " (no)",
                None => " (—)",
            };
            let cell = |ours: f64, paper: Option<f64>| match paper {
                Some(v) => format!("{} ({})", f4(ours), f4(v)),
                None => format!("{} (—)", f4(ours)),
            };
            let ratio_paper = match (p.time_s, lc_paper) {
                (Some(t), Some(l)) => format!("{:.2}", t[0] / l[0]),
                _ => "—".into(),
            };
            match &r.evaluation {
                Some(e) => {
                    let d = e.dcm_error_second_step_m;
                    let time = r
                        .timing
                        .map(|t| format!("{:.2} [{:.2}-{:.2}]", t.median, t.min, t.max))
                        .unwrap_or_else(|| "—".into());
                    let ratio = self
                        .time_ratio(r.method)
                        .map(|v| format!("{v:.2}"))
                        .unwrap_or_else(|| "—".into());
                    let paper_time = p
                        .time_s
                        .map(|t| format!("; {:.2} ± {:.2} s", t[0], t[1]))
                        .unwrap_or_default();
                    let _ = writeln!(
                        s,
                        "| {} | {} | {}{} | {:.2e} | {} | {} | {} | {} | {}{} | {} ({}) |",
                        r.method.label(),
                        r.method.solver(),
                        if e.safety.zero_step_capturable {
                            "yes"
                        } else {
                            "**no**"
                        },
                        paper_safe,
                        e.safety.worst_violation_m,
                        cell(d.max[0], p.dcm_max_m.map(|v| v[0])),
                        cell(d.max[1], p.dcm_max_m.map(|v| v[1])),
                        cell(d.mean[0], p.dcm_mean_m.map(|v| v[0])),
                        cell(d.mean[1], p.dcm_mean_m.map(|v| v[1])),
                        time,
                        paper_time,
                        ratio,
                        ratio_paper
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        "| {} | {} | failed: {} | — | — | — | — | — | — | — ({ratio_paper}) |",
                        r.method.label(),
                        r.method.solver(),
                        r.error.as_deref().unwrap_or("?")
                    );
                }
            }
        }
        let _ = writeln!(
            s,
            "\nTime per plan: wall clock on this machine, every method's plan from the request to the trajectory, the methods taking turns within each run. LC-KMP is timed cold (a fresh `Planner` per plan, by `safegait::apps::bench::bench_replans` as in `safegait bench`), like the baselines, which build and solve their QPs from scratch at every plan; its time includes the 1 ms verification of every row and the 1 kHz sampling, which the baselines do not do."
        );
        if let Some(st) = &self.lc_kmp_stages_ms {
            let _ = writeln!(
                s,
                "LC-KMP cold stages (medians, ms): assembly {:.3}, QP {:.3}, row generation {:.3}, 1 ms verification {:.3}, 1 kHz evaluation {:.3}.",
                st.assembly, st.qp, st.generation, st.verification, st.evaluation
            );
        }
        if let Some(w) = &self.lc_kmp_warm {
            let _ = writeln!(
                s,
                "LC-KMP warm-started (one `Planner` replanning the same request {} times; the first plan is cold): {:.2} ms [{:.2}-{:.2}], ratio of the cold time {:.2}.",
                w.runs,
                w.median,
                w.min,
                w.max,
                self.lc_median().map(|c| w.median / c).unwrap_or(f64::NAN)
            );
        }
        let _ = writeln!(
            s,
            "\nBeyond the tables (same judge for all): CoM speed and offset from `d^(i+1)` at 2T, implied CoP (eq. 7, true omega) outside the support, omega of eq. (8) over the plan.\n"
        );
        let _ = writeln!(
            s,
            "| Method | final speed (m/s) | final CoM offset (m) | CoP outside support (m) | omega range (1/s) | linearised eq. (26) violation (m) | QPs | GI iterations | rows in QP / candidates |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
        for r in &self.results {
            if let Some(e) = &r.evaluation {
                let v = e.final_velocity_mps;
                let st = &r.stats;
                let _ = writeln!(
                    s,
                    "| {} | {:.2e} | {:.4} | {:.4} | {:.2}-{:.2} | {:.2e} | {} | {} | {} / {} |",
                    r.method.label(),
                    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
                    e.final_com_offset_m,
                    e.cop_outside_support_max_m,
                    e.omega_min,
                    e.omega_max,
                    e.safety.linearized_violation_m,
                    st.qp_solves,
                    st.qp_iterations,
                    st.rows_in_qp,
                    st.candidate_rows
                );
            }
        }
        if let Some(p) = &self.lc_kmp_paper_formulation {
            let _ = writeln!(
                s,
                "\nFor reference, LC-KMP with the paper's formulation as written (rows at the 25 ms reference times only, eq. 31): {} per plan; 1 ms-grid verification {} (worst row violation {:.2e}); zero-step check {}.",
                p.time_ms
                    .map(|t| format!("{:.2} ms [{:.2}-{:.2}]", t.median, t.min, t.max))
                    .unwrap_or_else(|| "—".into()),
                if p.verified { "passed" } else { "failed" },
                p.violation_max_dense,
                match p.zero_step_capturable {
                    Some(true) => "passed",
                    Some(false) => "failed",
                    None => "—",
                }
            );
        }
        let _ = writeln!(
            s,
            "MPC rows entered the QPs {} (the optimum does not depend on it).",
            match self.row_strategy {
                RowStrategy::Lazy => "lazily, as LC-KMP's planner does",
                RowStrategy::All => "all at once",
            }
        );
        let _ = writeln!(s, "\nClaims ({}):\n", self.task.name());
        for c in self.claims() {
            let _ = writeln!(
                s,
                "- **{}** — {}: {}.",
                c.verdict.text(),
                c.statement,
                c.evidence
            );
        }
        s
    }

    /// `trajectories.csv`: t and, per method, the CoM and the true DCM on the 1 ms grid
    /// (wide: `<method>_cx`, ...). [`Comparison::long_csv`] has everything in long format.
    pub fn trajectories_csv(&self) -> String {
        let ok: Vec<&MethodResult> = self
            .results
            .iter()
            .filter(|r| r.trajectory.is_some())
            .collect();
        let mut names: Vec<(String, &str)> = vec![("t".into(), "s")];
        for r in &ok {
            for c in ["cx", "cy", "cz", "dcm_x", "dcm_y"] {
                names.push((format!("{}_{c}", r.method.key()), "m"));
            }
        }
        let cols: Vec<(&str, &str)> = names.iter().map(|(n, u)| (n.as_str(), *u)).collect();
        let mut out = CsvText::new(&cols);
        let cons = crate::constraints::Constraints::new(
            &self.robot,
            &self.footholds,
            crate::constraints::ConstraintSpec::paper(),
        );
        for t in crate::baselines::evaluate::dense_times(&self.robot) {
            let mut row = vec![f(t, 3)];
            for r in &ok {
                if let Some(tr) = &r.trajectory {
                    let e = tr.eval(t);
                    let xi = crate::baselines::evaluate::true_dcm(&cons, t, &e);
                    row.extend([e[0], e[1], e[2], xi[0], xi[1]].map(|v| f(v, 9)));
                }
            }
            out.row(&row);
        }
        out.finish()
    }

    /// `compare.csv`: every method's trajectory in long format, one row per method and 1 ms
    /// time (world frame): the method key, t, the CoM state `c, dc, ddc`, the true DCM and
    /// the implied CoP (omega of eq. 8), the phase, the DCM capture region of the phase
    /// (eqs. 19-22) and the extent of the support polygon of the phase per axis.
    pub fn long_csv(&self) -> String {
        let mut cols: Vec<(&str, &str)> = vec![("method", "-"), ("t", "s")];
        cols.extend(crate::util::table::ETA_UNITS);
        cols.extend([
            ("dcm_x", "m"),
            ("dcm_y", "m"),
            ("cop_x", "m"),
            ("cop_y", "m"),
            ("phase", "-"),
            ("dcm_x_lo", "m"),
            ("dcm_x_hi", "m"),
            ("dcm_y_lo", "m"),
            ("dcm_y_hi", "m"),
            ("support_x_lo", "m"),
            ("support_x_hi", "m"),
            ("support_y_lo", "m"),
            ("support_y_hi", "m"),
        ]);
        let mut out = CsvText::new(&cols);
        let cons = crate::constraints::Constraints::new(
            &self.robot,
            &self.footholds,
            crate::constraints::ConstraintSpec::paper(),
        );
        let times = crate::baselines::evaluate::dense_times(&self.robot);
        let mut row: Vec<Cell> = Vec::with_capacity(cols.len());
        for r in &self.results {
            let Some(tr) = &r.trajectory else { continue };
            for &t in &times {
                let e = tr.eval(t);
                let w = cons.true_omega(t, &e);
                let xi = crate::model::vhip::dcm(&e, w);
                let cop = crate::model::vhip::cop(&e, w);
                let phase = cons.phases.phase_at(t);
                row.clear();
                row.push(s(r.method.key()));
                row.push(f(t, 3));
                row.extend(e.iter().map(|v| f(*v, 9)));
                row.extend([xi[0], xi[1], cop[0], cop[1]].map(|v| f(v, 9)));
                row.push(s(phase.name()));
                for a in 0..2 {
                    let b = crate::constraints::dcm::region(&cons, t, phase, a);
                    row.extend([b.min, b.max].map(|v| f(v, 9)));
                }
                let poly = &cons.polygons[phase.index()];
                for a in 0..2 {
                    let lo = poly
                        .vertices
                        .iter()
                        .map(|v| v[a])
                        .fold(f64::INFINITY, f64::min);
                    let hi = poly
                        .vertices
                        .iter()
                        .map(|v| v[a])
                        .fold(f64::NEG_INFINITY, f64::max);
                    row.extend([lo, hi].map(|v| f(v, 9)));
                }
                out.row(&row);
            }
        }
        out.finish()
    }
}
