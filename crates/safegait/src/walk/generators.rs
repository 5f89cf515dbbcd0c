//! The generators of a walk: one [`Generator`] per distinct step timing of the scenario
//! (a skill, or a baseline's precomputation, is made for one `(T, T_d / T)`).
//!
//! A plan uses the timing of the step it starts (the step landing on foothold `k+2`) for
//! both of its steps; the second step is replanned anyway. For every distinct timing the
//! robot is cloned with that `T` and double-support ratio and a generator is built for it.
//! For LC-KMP the demonstrations are first brought to the scenario's robot at its own step
//! time (`DemoSet::for_robot`: Remark 3 scaling when they were recorded on another robot),
//! then time-scaled to the step's `T` (`DemoSet::time_scaled`): a new set with that step
//! time, from which a skill is learned for the robot with that timing (the set is checked
//! against it, as every set is against the robot it is for).

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::learn::Skill;
use crate::model::Robot;
use crate::plan::{Generator, LcKmp, PlannerSettings};

use super::footsteps::StepTiming;
use super::runner::WalkError;
use super::scenario::Scenario;

/// One generator per step timing of a scenario.
pub struct GeneratorSet {
    name: String,
    by_timing: BTreeMap<(u64, u64), Box<dyn Generator>>,
}

impl std::fmt::Debug for GeneratorSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GeneratorSet")
            .field("name", &self.name)
            .field("timings", &self.by_timing.len())
            .finish()
    }
}

fn key(t: &StepTiming) -> (u64, u64) {
    (
        (t.step_time_s * 1e6).round() as u64,
        t.double_support_ratio.to_bits(),
    )
}

impl GeneratorSet {
    /// A generator for every timing of `scenario` (in order of first use), made by `make`
    /// for the scenario's robot with that timing.
    pub fn build(
        scenario: &Scenario,
        name: &str,
        mut make: impl FnMut(&Robot) -> Result<Box<dyn Generator>, WalkError>,
    ) -> Result<GeneratorSet, WalkError> {
        let mut by_timing = BTreeMap::new();
        for timing in scenario.timings() {
            let robot = timing.apply(&scenario.robot);
            by_timing.insert(key(&timing), make(&robot)?);
        }
        Ok(GeneratorSet {
            name: name.to_string(),
            by_timing,
        })
    }

    /// LC-KMP: a skill learned for every timing of `scenario`. A pushed state outside the
    /// capture region is planned from the nearest capturable one (the closest safe plan)
    /// rather than refused.
    pub fn lc_kmp(scenario: &Scenario) -> Result<GeneratorSet, WalkError> {
        Self::lc_kmp_with(
            scenario,
            PlannerSettings {
                project_uncapturable_state: true,
                ..PlannerSettings::default()
            },
        )
    }

    /// [`GeneratorSet::lc_kmp`] with the planner's `settings` (the walk's own have
    /// `project_uncapturable_state` on; a search setting changes what a plan costs, not
    /// the plan).
    pub fn lc_kmp_with(
        scenario: &Scenario,
        settings: PlannerSettings,
    ) -> Result<GeneratorSet, WalkError> {
        // The demonstrations for the scenario's robot at its own step time.
        let for_robot = scenario
            .demos
            .for_robot(&scenario.source_robot, &scenario.robot)?;
        Self::build(scenario, "lc-kmp", |robot| {
            // ... time-scaled to this timing: a set for `robot`, with its step time.
            let demos = for_robot.time_scaled(robot.step_time_s);
            let skill = Skill::learn(robot, &demos, robot, &scenario.learn, &scenario.formulation)?;
            Ok(Box::new(LcKmp::with_settings(
                Arc::new(skill),
                settings.clone(),
            )))
        })
    }

    /// Every generator wrapped by `f` (e.g. to log, perturb or hide what it returns),
    /// under a new name.
    pub fn wrap(
        self,
        name: &str,
        mut f: impl FnMut(Box<dyn Generator>) -> Box<dyn Generator>,
    ) -> GeneratorSet {
        GeneratorSet {
            name: name.to_string(),
            by_timing: self.by_timing.into_iter().map(|(k, g)| (k, f(g))).collect(),
        }
    }

    /// The generator for a timing.
    pub fn get(&self, timing: &StepTiming) -> Option<&dyn Generator> {
        self.by_timing.get(&key(timing)).map(|g| g.as_ref())
    }

    /// The generators' name (`lc-kmp`, a baseline's key, ...).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of generators (one per timing).
    pub fn len(&self) -> usize {
        self.by_timing.len()
    }

    /// True if there is none.
    pub fn is_empty(&self) -> bool {
        self.by_timing.is_empty()
    }

    /// Skills learned (LC-KMP: one per step timing; 0 for generators that learn nothing,
    /// i.e. report no learning time).
    pub fn skills(&self) -> usize {
        self.by_timing
            .values()
            .filter(|g| g.learn_ms() > 0.0)
            .count()
    }

    /// Time the generators spent learning or precomputing (ms).
    pub fn learn_ms(&self) -> f64 {
        self.by_timing.values().map(|g| g.learn_ms()).sum()
    }
}
