//! Latency of a replan with step adjustment against the fixed-foothold replan of the same
//! pushed state (`safegait bench`, issue 17).
//!
//! A push is applied to a closed-loop walk and the walk is stepped until push detection
//! ([`detect_push`]) fires; that measured state is the request. The *fixed* replan plans the
//! window from the re-anchored start on the nominal footholds (one plan); the *adjusted*
//! replan makes the whole decision of [`plan_adjusted`] (ranking the candidate footholds,
//! planning the best [`max_plans`](crate::walk::StepAdjustSettings::max_plans), choosing).
//! Both are timed on the same requests, alternating, in one run. The same pushes also
//! give the states after a touchdown that trigger [`replan_after_touchdown`], whose
//! whole replan (bisections included) is timed too.

use std::time::Instant;

use serde::Serialize;

use super::bench::Summary;
use crate::sim::push::{Push, PushDirection, PushSize};
use crate::walk::horizon::{CyclePlan, plan_cycle};
use crate::walk::runner::{Mode, WalkError, Walker};
use crate::walk::step_adjust::{
    PlanContext, PushReplan, Recovery, detect_push, plan_adjusted, replan_after_touchdown,
};
use crate::walk::{Foothold, GeneratorSet, Scenario};

/// The push-replan series of `safegait bench`.
#[derive(Debug, Clone, Serialize)]
pub struct PushReplanBench {
    /// Scenario walked.
    pub scenario: String,
    /// Pushed states measured (pushes that were detected before the touchdown).
    pub requests: usize,
    /// Repeats of each request per kind.
    pub repeats: usize,
    /// The fixed-foothold replan (ms).
    pub fixed_ms: Summary,
    /// The replan with step adjustment, the whole decision (ms).
    pub adjusted_ms: Summary,
    /// `adjusted_ms.median / fixed_ms.median` (goal: at most 2).
    pub median_ratio: f64,
    /// `adjusted_ms.p99 / fixed_ms.p99` (goal: at most 2).
    pub p99_ratio: f64,
    /// Plans per decision (median).
    pub plans_median: f64,
    /// Goldfarb-Idnani iterations of the fixed-foothold replan (median over the requests;
    /// deterministic, unlike the times: how hard its QP is).
    pub fixed_qp_iterations_median: f64,
    /// Goldfarb-Idnani iterations of the plan the decision with step adjustment hands over
    /// (median over the requests; with one plan per decision in the median, the cost of
    /// the decision's QP against the fixed one's).
    pub adjusted_qp_iterations_median: f64,
    /// Rows that entered the fixed-foothold replan's QP (median over the requests).
    pub fixed_rows_median: f64,
    /// Rows that entered the QP of the plan the decision hands over (median).
    pub adjusted_rows_median: f64,
    /// Candidate footholds ranked per decision (median).
    pub ranked_median: f64,
    /// Requests whose decision moved the foothold.
    pub moved: usize,
    /// States after a touchdown whose DCM left the band (the walks of the same pushes).
    pub touchdown_requests: usize,
    /// The replan after the touchdown ([`replan_after_touchdown`]: through the measured
    /// state, with its bisections when no plan passes through it), ms; `None` without such
    /// states.
    pub after_touchdown_ms: Option<Summary>,
    /// Plans per replan after the touchdown (median).
    pub after_touchdown_plans_median: f64,
}

/// A state after a touchdown that triggers [`replan_after_touchdown`]: the walk's footholds,
/// active plan, tick and measured state.
struct TouchdownState {
    footholds: Vec<Foothold>,
    active: CyclePlan,
    tick: u64,
    measured: crate::model::Eta,
}

/// Walk `scenario` in closed loop with `push` until, after the push, a touchdown replan is
/// due ([`replan_after_touchdown`] answers, asked with a recovery of its own so the walk's
/// is untouched); within 2 s of the push.
fn touchdown_state(
    scenario: &Scenario,
    generators: &GeneratorSet,
    push: Push,
) -> Result<Option<TouchdownState>, WalkError> {
    let ctx = PlanContext {
        generators,
        scenario,
    };
    let mut w = Walker::new(scenario, generators, Mode::ClosedLoop, false)?;
    w.set_future_pushes(vec![push]);
    while !w.finished() && w.time_s() < push.time_s + 2.0 {
        if w.time_s() > push.time_s
            && let Some(active) = w.active_plan()
        {
            let measured = w.measured_state();
            let mut probe = Recovery::default();
            if replan_after_touchdown(&ctx, w.footholds(), active, w.tick(), &measured, &mut probe)
                .is_some()
            {
                return Ok(Some(TouchdownState {
                    footholds: w.footholds().to_vec(),
                    active: active.clone(),
                    tick: w.tick(),
                    measured,
                }));
            }
        }
        w.step();
    }
    Ok(None)
}

/// A detected push: the walk's footholds and active plan at that tick, and the replan.
pub struct PushedState {
    /// The walk's footholds at the detection.
    pub footholds: Vec<Foothold>,
    /// The plan the walk was following.
    pub active: CyclePlan,
    /// The replan push detection asks for ([`detect_push`]).
    pub push: PushReplan,
}

/// Walk `scenario` in closed loop with `push` and step until push detection fires (within
/// 1 s of the push; a push too small to leave the band, or one after the touchdown, gives
/// no request).
pub fn pushed_state(
    scenario: &Scenario,
    generators: &GeneratorSet,
    push: Push,
) -> Result<Option<PushedState>, WalkError> {
    let mut w = Walker::new(scenario, generators, Mode::ClosedLoop, false)?;
    w.set_future_pushes(vec![push]);
    while !w.finished() && w.time_s() < push.time_s + 1.0 {
        if w.time_s() > push.time_s
            && let Some(active) = w.active_plan()
            && let Some(p) = detect_push(scenario, active, w.tick(), &w.measured_state())
        {
            return Ok(Some(PushedState {
                footholds: w.footholds().to_vec(),
                active: active.clone(),
                push: p,
            }));
        }
        w.step();
    }
    Ok(None)
}

/// The pushes of the series: every direction, impulses `impulses_ns`, at `time_s`.
pub fn push_set(time_s: f64, impulses_ns: &[f64]) -> Vec<Push> {
    let dirs = [
        PushDirection::Forward,
        PushDirection::Backward,
        PushDirection::Left,
        PushDirection::Right,
    ];
    dirs.iter()
        .flat_map(|&direction| {
            impulses_ns.iter().map(move |&j| Push {
                time_s,
                size: PushSize::ImpulseNs(j),
                direction,
            })
        })
        .collect()
}

/// Time the fixed and the adjusted replan of every detected push of `pushes`, `repeats`
/// times each (alternating, so load affects both alike).
pub fn bench_push_replans(
    scenario: &Scenario,
    generators: &GeneratorSet,
    pushes: &[Push],
    repeats: usize,
) -> Result<PushReplanBench, WalkError> {
    let mut states = Vec::new();
    for p in pushes {
        if let Some(s) = pushed_state(scenario, generators, *p)? {
            states.push(s);
        }
    }
    let ctx = PlanContext {
        generators,
        scenario,
    };
    let (mut fixed, mut adjusted, mut plans, mut ranked) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    // Iterations and rows of the fixed and of the adjusted plan, per request.
    let mut qp: [[Vec<f64>; 2]; 2] = Default::default();
    let mut count = |k: usize, p: &Result<CyclePlan, _>| {
        if let Ok(p) = p {
            qp[k][0].push(p.stats.qp_iterations as f64);
            qp[k][1].push(p.stats.rows_in_qp as f64);
        }
    };
    let mut moved = 0;
    for s in &states {
        let a = &s.active;
        for r in 0..repeats.max(1) {
            let t0 = Instant::now();
            let f = plan_cycle(
                generators,
                &scenario.robot,
                &scenario.formulation.constraints,
                &s.footholds,
                a.cycle,
                Some(s.push.start),
                a.start_s,
                a.start_tick,
                a.final_plan,
            );
            fixed.push(t0.elapsed().as_secs_f64() * 1e3);
            let mut footholds = s.footholds.clone();
            let mut recovery = Recovery::default();
            let t0 = Instant::now();
            let d = plan_adjusted(
                &ctx,
                &mut footholds,
                a.cycle,
                Some(s.push.start),
                a.start_s,
                a.start_tick,
                a.final_plan,
                s.push.criterion,
                "push_detected",
                s.push.time_s,
                &mut recovery,
                None,
            );
            adjusted.push(t0.elapsed().as_secs_f64() * 1e3);
            if r == 0 {
                count(0, &f);
                count(1, &d);
            }
            drop(d);
            if r == 0
                && let Some(adj) = recovery.adjustments.first()
            {
                plans.push(adj.candidates as f64);
                ranked.push(adj.ranked as f64);
                moved += usize::from(adj.adjusted.is_some());
            }
            drop(f);
        }
    }
    // The replan after the touchdown, on the states the same pushes lead to.
    let mut touchdowns = Vec::new();
    for p in pushes {
        if let Some(s) = touchdown_state(scenario, generators, *p)? {
            touchdowns.push(s);
        }
    }
    let (mut after, mut after_plans) = (Vec::new(), Vec::new());
    for s in &touchdowns {
        for r in 0..repeats.max(1) {
            let mut recovery = Recovery::default();
            let t0 = Instant::now();
            let d = replan_after_touchdown(
                &ctx,
                &s.footholds,
                &s.active,
                s.tick,
                &s.measured,
                &mut recovery,
            );
            after.push(t0.elapsed().as_secs_f64() * 1e3);
            if r == 0
                && let Some(d) = &d
            {
                after_plans.push(d.plans as f64);
            }
        }
    }
    let (fixed_ms, adjusted_ms) = (Summary::of(&fixed), Summary::of(&adjusted));
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    Ok(PushReplanBench {
        scenario: scenario.name.clone(),
        requests: states.len(),
        repeats: repeats.max(1),
        median_ratio: ratio(adjusted_ms.median, fixed_ms.median),
        p99_ratio: ratio(adjusted_ms.p99, fixed_ms.p99),
        fixed_ms,
        adjusted_ms,
        plans_median: Summary::of(&plans).median,
        fixed_qp_iterations_median: Summary::of(&qp[0][0]).median,
        adjusted_qp_iterations_median: Summary::of(&qp[1][0]).median,
        fixed_rows_median: Summary::of(&qp[0][1]).median,
        adjusted_rows_median: Summary::of(&qp[1][1]).median,
        ranked_median: Summary::of(&ranked).median,
        moved,
        touchdown_requests: touchdowns.len(),
        after_touchdown_ms: (!after.is_empty()).then(|| Summary::of(&after)),
        after_touchdown_plans_median: Summary::of(&after_plans).median,
    })
}
