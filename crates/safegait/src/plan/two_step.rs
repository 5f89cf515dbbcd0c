//! A verified two-step plan: `eta(t)` at any `t in [0, 2T]` in the world frame, its samples
//! on the 1 ms grid with the true DCM and the implied CoP, the capture bounds, the support
//! polygons and the report.

use std::sync::{Arc, OnceLock};

use crate::constraints::geometry::Polygon;
use crate::constraints::{Constraints, Phase};
use crate::learn::Skill;
use crate::learn::kmp::KernelBasis;
use crate::model::{Eta, Footholds, Interval, Robot, vhip};

use super::desired::DesiredPoint;
use super::frame::Frame;
use super::report::PlanReport;

/// A two-step plan (Sections IV-VI): evaluates `eta(t) = [c, dc, ddc]` at any
/// `t in [0, 2T]` (world frame), with its DCM, CoP, bounds and report.
#[derive(Debug, Clone)]
pub struct Plan {
    pub(crate) basis: Arc<KernelBasis>,
    pub(crate) robot: Arc<Robot>,
    pub(crate) z: Vec<f64>,
    pub(crate) frame: Frame,
    /// The rows in the canonical frame, as planned.
    pub(crate) canonical: Constraints,
    /// The rows in the world frame, built when first asked for.
    pub(crate) world: OnceLock<Constraints>,
    /// Footholds (world frame).
    pub footholds: Footholds,
    /// The desired points the plan was asked to pass through (world frame).
    pub desired: [DesiredPoint; 4],
    /// The 1 ms sample times (s), shared with the skill.
    pub(crate) times: Arc<[f64]>,
    /// `eta` at [`Plan::times`] (world frame).
    pub samples: Vec<Eta>,
    /// The true DCM `[x, y]` (eq. 9, omega of eq. 8) at [`Plan::times`] (world frame).
    pub dcm: Vec<[f64; 2]>,
    /// The implied CoP `[x, y]` (eq. 7, omega of eq. 8) at [`Plan::times`] (world frame).
    pub cop: Vec<[f64; 2]>,
    /// What was measured.
    pub report: PlanReport,
}

impl Plan {
    /// A plan of `skill` not made yet, for [`Planner::plan_into`](super::Planner::plan_into)
    /// to fill: zero coefficients on the paper's Task 1 footholds, a report that is not
    /// verified.
    pub(crate) fn empty(skill: &Skill) -> Plan {
        let robot = &skill.robot;
        let footholds = crate::model::Task::Task1.footholds(robot);
        let frame = Frame::of(&footholds);
        let canonical = Constraints::new(
            robot,
            &frame.footholds_to_canonical(&footholds),
            skill.formulation.constraints.clone(),
        );
        let desired = [0.0; 4].map(|t| DesiredPoint {
            t,
            eta: Eta::zeros(),
        });
        Plan {
            basis: Arc::clone(&skill.basis),
            robot: Arc::clone(robot),
            z: vec![0.0; skill.basis.dim()],
            frame,
            canonical,
            world: OnceLock::new(),
            footholds,
            desired,
            times: Arc::clone(&skill.dense_times_s),
            samples: Vec::new(),
            dcm: Vec::new(),
            cop: Vec::new(),
            report: PlanReport::empty(skill.basis.dim()),
        }
    }

    /// Duration 2T (s).
    pub fn duration(&self) -> f64 {
        self.canonical.phases.end()
    }

    /// The 1 ms sample times of [`Plan::samples`] (s), `0, 0.001, ..., 2T`.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// `eta(t)` in the world frame into `out` (t is clamped to `[0, 2T]`); allocates
    /// nothing, for a control loop evaluating the plan at 1 kHz.
    pub fn eval_into(&self, t: f64, out: &mut [f64; 9]) {
        let t = t.clamp(0.0, self.duration());
        self.basis.eta_into(t, &self.z, out);
        self.frame.to_world_in_place(out);
    }

    /// `eta(t)` in the world frame (t is clamped to `[0, 2T]`).
    pub fn eval(&self, t: f64) -> Eta {
        let mut out = [0.0; 9];
        self.eval_into(t, &mut out);
        Eta::from(out)
    }

    /// Phase at t (eq. 18).
    pub fn phase(&self, t: f64) -> Phase {
        self.canonical.phases.phase_at(t)
    }

    /// Height of the ground under the CoM for the true omega at t (world frame, m).
    pub fn support_height(&self, t: f64) -> f64 {
        self.frame.z_to_world(self.canonical.support_height(t))
    }

    /// True omega of eq. (8) at t for a world-frame state.
    pub fn omega(&self, t: f64, eta: &Eta) -> f64 {
        vhip::omega(eta, self.support_height(t), self.canonical.gravity)
    }

    /// True DCM `[x, y]` (eq. 9 with omega of eq. 8) of a world-frame state at t.
    pub fn dcm(&self, t: f64, eta: &Eta) -> [f64; 2] {
        vhip::dcm(eta, self.omega(t, eta))
    }

    /// Implied CoP `[x, y]` (eq. 7 with omega of eq. 8) of a world-frame state at t.
    pub fn cop(&self, t: f64, eta: &Eta) -> [f64; 2] {
        vhip::cop(eta, self.omega(t, eta))
    }

    /// DCM capture region `[x, y]` at t (world frame, eqs. 19-22).
    pub fn dcm_bounds(&self, t: f64) -> [Interval; 2] {
        let p = self.phase(t);
        [
            crate::constraints::dcm::region(self.constraints(), t, p, 0),
            crate::constraints::dcm::region(self.constraints(), t, p, 1),
        ]
    }

    /// The support polygon of a phase (world frame): the sole in single support, the convex
    /// hull of both soles in double support.
    pub fn support_polygon(&self, phase: Phase) -> &Polygon {
        &self.constraints().polygons[phase.index()]
    }

    /// The rows and regions in the world frame (bounds, soles, support polygons; built
    /// once, when first asked for).
    pub fn constraints(&self) -> &Constraints {
        self.world.get_or_init(|| {
            Constraints::new(&self.robot, &self.footholds, self.canonical.spec.clone())
        })
    }

    /// Coefficients in the kernel basis (canonical frame).
    pub fn coefficients(&self) -> &[f64] {
        &self.z
    }

    /// The rows in the skill's canonical frame (same labels as in the world frame).
    pub fn canonical_constraints(&self) -> &Constraints {
        &self.canonical
    }

    /// The frame the plan was made in (world <-> canonical).
    pub fn frame(&self) -> &Frame {
        &self.frame
    }
}
