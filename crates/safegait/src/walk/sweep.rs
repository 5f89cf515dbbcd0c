//! Push sweeps: the largest push a walk survives, found by bisection on the impulse.
//!
//! The walk runs once, without the scenario's own pushes, up to the push time; every trial
//! continues a copy of that state with one push of the trial impulse (the walk before the
//! push does not depend on it, so this gives the same result as a full run, in a fraction
//! of the time). A trial **survives** when the robot does not fall and stops on one foot.
//! The impulse is doubled from `initial_ns` until a trial fails (or `max_ns` is reached),
//! then the interval is halved until it is narrower than `tolerance_ns`. Survival need not
//! be monotone in the impulse (a recovery that moves a foot or changes a step's timing can
//! fail at one push and succeed at a larger one), so `checks` impulses evenly spaced from
//! half the boundary found up to it are tried too: a failure among them becomes the new
//! upper end, the bisection resumes below it, and the check is repeated below the new
//! boundary. The result is the largest impulse survived with every tried impulse below it
//! down to half of it survived, with every trial listed.

use serde::Serialize;

use crate::constraints::geometry::{Foot, Polygon};
use crate::model::InputError;
use crate::model::robot::Interval;
use crate::sim::fall::{StanceInfo, stance_region};
use crate::sim::push::{Push, PushDirection, PushSize};

use super::generators::GeneratorSet;
use super::runner::{Mode, WalkError, Walker};
use super::scenario::Scenario;
use super::step_adjust::soonest_touchdowns;

/// Settings of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSettings {
    /// Push time (s).
    pub time_s: f64,
    /// First impulse tried after zero (N s).
    pub initial_ns: f64,
    /// Largest impulse tried (N s).
    pub max_ns: f64,
    /// Width of the final bracket (N s).
    pub tolerance_ns: f64,
    /// Impulses tried below the bisection's boundary, evenly spaced from half of it up to
    /// it (module documentation); 0: the bisection alone.
    pub checks: usize,
}

/// One trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trial {
    /// Impulse (N s).
    #[serde(rename = "impulse_Ns")]
    pub impulse_ns: f64,
    /// Survived (no fall, stopped).
    pub survived: bool,
    /// Fell.
    pub fell: bool,
    /// Cycles planned from a state that was not capturable.
    pub not_capturable: usize,
}

/// The result of one direction in one mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DirectionSweep {
    /// Largest impulse survived (N s).
    #[serde(rename = "largest_survived_Ns")]
    pub largest_survived_ns: f64,
    /// Smallest impulse that failed (N s); `None` if `max_ns` was survived.
    #[serde(rename = "smallest_failed_Ns")]
    pub smallest_failed_ns: Option<f64>,
    /// The walk failed even without a push.
    pub fails_without_push: bool,
    /// Every trial in order.
    pub trials: Vec<Trial>,
    /// The analytic N-step capture ceiling (N = 1, 2, 3) of this push ([`capture_ceilings`]).
    #[serde(rename = "capture_ceiling_Ns")]
    pub capture_ceiling_ns: Option<[f64; 3]>,
    /// The same ceiling with the soonest step the walk may take instead of the scheduled
    /// one ([`soonest_step_ceilings`]); `None` without other step times.
    #[serde(rename = "capture_ceiling_soonest_step_Ns")]
    pub capture_ceiling_soonest_step_ns: Option<[f64; 3]>,
}

/// The largest impulse in `direction` after which the state is still N-step capturable
/// (N = 1, 2, 3) for the robot, as the linear inverted pendulum models it (Koolen et al.
/// 2012; docs/method.md section 15): `J_N = m omega_0 (b_N - xi)` along the push axis, with
/// `xi` the DCM of the active plan at the push time, `omega_0 = sqrt(g / z_c)` and `b_N`
/// the bound of the N-step viable capture region of the stance foot
/// ([`crate::sim::fall::stance_region`] with omega fixed at `omega_0`: CoP anywhere in the
/// sole, the first step after the time left to the scheduled touchdown, later steps every
/// `T`, each up to the robot's step limits, lateral limits alternating). `None` without an
/// active plan or a mass.
pub fn capture_ceilings(
    scenario: &Scenario,
    walker: &Walker<'_>,
    direction: PushDirection,
) -> Option<[f64; 3]> {
    ceilings(scenario, walker, direction, false)
}

/// [`capture_ceilings`] with the soonest step push recovery may take
/// ([`soonest_touchdowns`]: the first touchdown at the earliest of the
/// step times of `[step_adjustment] step_times_s`, later steps at the shortest of them),
/// as the fall check of such a walk uses it. `None` without other step timings
/// (`step_times_s` or `double_support_ratios`).
pub fn soonest_step_ceilings(
    scenario: &Scenario,
    walker: &Walker<'_>,
    direction: PushDirection,
) -> Option<[f64; 3]> {
    let settings = &scenario.step_adjustment;
    if settings.step_times_s.is_empty() && settings.double_support_ratios.is_empty() {
        return None;
    }
    ceilings(scenario, walker, direction, true)
}

fn ceilings(
    scenario: &Scenario,
    walker: &Walker<'_>,
    direction: PushDirection,
    soonest: bool,
) -> Option<[f64; 3]> {
    let mass = scenario.mass_kg?;
    let plan = walker.active_plan()?;
    let tau = walker.time_s() - plan.start_s;
    let (tt, td) = (plan.step_time_s, plan.constraints.phases.touchdown());
    // The base walk has no push yet: its replan inside the step is still to come.
    let (td_now, td_next, tt_min) = if soonest {
        soonest_touchdowns(
            &scenario.step_adjustment,
            walker.footholds(),
            plan,
            tau,
            true,
        )
    } else {
        (td, td, tt)
    };
    let f = &plan.footholds;
    let (center, yaw, side, left) = if tau < td {
        (f.current, f.yaw[1], f.support, td_now - tau)
    } else {
        (f.next, f.yaw[2], f.support.other(), tt + td_next - tau)
    };
    let w0 = scenario.robot.omega0();
    let mut robot = scenario.robot.clone();
    robot.omega_per_s = Interval::new(w0, w0);
    let foot = Foot {
        center,
        rect_x: robot.foot_x_m,
        rect_y: robot.foot_y(side),
        yaw,
    };
    let support = Polygon::of_foot(&foot);
    let info = StanceInfo {
        support: &support,
        contacts: Vec::new(),
        stance: foot,
        stance_side: side,
        tau: left.max(0.0),
        step_time: tt_min,
    };
    let xi = plan.dcm(tau, &plan.eval(tau));
    let u = direction.unit();
    let axis = if u.x.abs() >= u.y.abs() { 0 } else { 1 };
    let positive = u[axis] > 0.0;
    let mut out = [0.0; 3];
    for (n, o) in out.iter_mut().enumerate() {
        let r = stance_region(&robot, &info, n + 1)[axis];
        let room = if positive {
            r.max - xi[axis]
        } else {
            xi[axis] - r.min
        };
        // Only the push's component along the axis moves the DCM along it.
        *o = (mass * w0 * room / u[axis].abs()).max(0.0);
    }
    Some(out)
}

/// The default push time of a sweep: the scenario's first push if it has one, otherwise the
/// middle of the single support of its middle cycle.
pub fn default_push_time(scenario: &Scenario) -> f64 {
    if let Some(p) = scenario.pushes.first() {
        return p.time_s;
    }
    let starts = scenario.cycle_starts();
    let k = starts.len() / 2;
    let t = scenario.footholds[k + 2].timing.step_time_s;
    starts.get(k).copied().unwrap_or(0.0) + 0.5 * t
}

/// Sweep one direction in one mode. `progress` is called after every trial.
pub fn sweep_direction(
    scenario: &Scenario,
    bank: &GeneratorSet,
    mode: Mode,
    direction: PushDirection,
    settings: &SweepSettings,
    progress: &mut dyn FnMut(&Trial),
) -> Result<DirectionSweep, WalkError> {
    if scenario.mass_kg.is_none() {
        return Err(InputError::field(
            "mass_kg",
            "a push sweep reports impulses in N s: the scenario needs mass_kg",
        )
        .in_file(&scenario.path)
        .into());
    }
    let mut quiet = scenario.clone();
    quiet.pushes.clear();
    let mut base = Walker::new(&quiet, bank, mode, false)?;
    base.run_until(settings.time_s);
    let capture_ceiling_ns = capture_ceilings(scenario, &base, direction);
    let capture_ceiling_soonest_step_ns = soonest_step_ceilings(scenario, &base, direction);
    let mut trials = Vec::new();
    let mut trial = |j: f64, trials: &mut Vec<Trial>| -> bool {
        let mut w = base.clone();
        w.set_future_pushes(vec![Push {
            time_s: settings.time_s,
            size: PushSize::ImpulseNs(j),
            direction,
        }]);
        let r = w.finish();
        let t = Trial {
            impulse_ns: j,
            survived: !r.summary.fell && r.summary.stopped,
            fell: r.summary.fell,
            not_capturable: r.summary.not_capturable,
        };
        progress(&t);
        let ok = t.survived;
        trials.push(t);
        ok
    };
    if !trial(0.0, &mut trials) {
        return Ok(DirectionSweep {
            largest_survived_ns: 0.0,
            smallest_failed_ns: Some(0.0),
            fails_without_push: true,
            trials,
            capture_ceiling_ns,
            capture_ceiling_soonest_step_ns,
        });
    }
    let (mut lo, mut hi) = (0.0, settings.initial_ns.min(settings.max_ns));
    loop {
        if !trial(hi, &mut trials) {
            break;
        }
        lo = hi;
        if hi >= settings.max_ns {
            return Ok(DirectionSweep {
                largest_survived_ns: lo,
                smallest_failed_ns: None,
                fails_without_push: false,
                trials,
                capture_ceiling_ns,
                capture_ceiling_soonest_step_ns,
            });
        }
        hi = (2.0 * hi).min(settings.max_ns);
    }
    loop {
        while hi - lo > settings.tolerance_ns {
            let mid = 0.5 * (lo + hi);
            if trial(mid, &mut trials) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        // Below the boundary, from half of it up (a trial already survived is not rerun).
        let n = settings.checks;
        let below = (0..n).map(|i| lo * (0.5 + 0.5 * i as f64 / n as f64));
        let mut failed = None;
        for j in below.filter(|&j| j > 0.0) {
            let known = trials
                .iter()
                .any(|t: &Trial| t.survived && (t.impulse_ns - j).abs() < 1e-12);
            if !known && !trial(j, &mut trials) {
                failed = Some(j);
                break;
            }
        }
        let Some(j) = failed else { break };
        hi = j;
        lo = trials
            .iter()
            .filter(|t| t.survived && t.impulse_ns < j)
            .map(|t| t.impulse_ns)
            .fold(0.0, f64::max);
    }
    Ok(DirectionSweep {
        largest_survived_ns: lo,
        smallest_failed_ns: Some(hi),
        fails_without_push: false,
        trials,
        capture_ceiling_ns,
        capture_ceiling_soonest_step_ns,
    })
}
