//! The scenario file's tables as TOML gives them, and the located checks of their values.

use std::path::Path;

use serde::Deserialize;

use crate::model::InputError;
use crate::model::limits::{
    DOUBLE_SUPPORT_RATIO_RANGE, STEP_TIME_RANGE_S, check_count, check_in_range,
};
use crate::model::num;
use crate::model::robot::Interval;
use crate::model::robot::Side;
use crate::model::toml_util::{key_line, xyz_opt};

use super::super::footsteps::StepTiming;
use super::TICK_S;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ScenarioFile {
    pub(super) name: Option<String>,
    pub(super) description: Option<String>,
    pub(super) robot: Option<String>,
    pub(super) mass_kg: Option<f64>,
    pub(super) skill: Option<SkillTable>,
    pub(super) start: Option<StartTable>,
    pub(super) timing: Option<TimingTable>,
    #[serde(default)]
    pub(super) steps: Vec<StepsTable>,
    #[serde(default)]
    pub(super) height: Vec<HeightTable>,
    #[serde(default)]
    pub(super) push: Vec<PushTable>,
    pub(super) brake: Option<BrakeTable>,
    pub(super) controller: Option<ControllerTable>,
    pub(super) simulation: Option<SimulationTable>,
    pub(super) step_adjustment: Option<StepAdjustTable>,
    #[serde(default)]
    pub(super) stepping_regions: Vec<RegionTable>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct StepAdjustTable {
    pub(super) enabled: Option<bool>,
    pub(super) dcm_band_m: Option<f64>,
    pub(super) grid_m: Option<f64>,
    pub(super) max_plans: Option<usize>,
    pub(super) step_times_s: Option<Vec<f64>>,
    pub(super) double_support_ratios: Option<Vec<f64>>,
    pub(super) replan_after_touchdown: Option<bool>,
    pub(super) choose_by_simulation: Option<bool>,
    pub(super) touchdown_bisections: Option<usize>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RegionTable {
    pub(super) x_m: [f64; 2],
    pub(super) y_m: [f64; 2],
    pub(super) z_m: f64,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct SkillTable {
    pub(super) demos: Option<String>,
    pub(super) source_robot: Option<String>,
    pub(super) formulation: Option<String>,
    pub(super) components: Option<usize>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct StartTable {
    pub(super) support: Option<Side>,
    #[serde(default, deserialize_with = "xyz_opt")]
    pub(super) position_m: Option<[f64; 3]>,
    pub(super) width_m: Option<f64>,
    pub(super) yaw: Option<f64>,
    pub(super) state: Option<String>,
    pub(super) weight_shift_m: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct TimingTable {
    pub(super) step_time_s: Option<f64>,
    pub(super) double_support_ratio: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StepsTable {
    pub(super) kind: String,
    pub(super) count: Option<usize>,
    pub(super) length_m: Option<f64>,
    pub(super) width_m: Option<f64>,
    pub(super) rise_m: Option<f64>,
    pub(super) run_m: Option<f64>,
    pub(super) heights_m: Option<Vec<f64>>,
    pub(super) x: Option<f64>,
    pub(super) y: Option<f64>,
    pub(super) z: Option<f64>,
    pub(super) side: Option<Side>,
    pub(super) angle_deg: Option<f64>,
    pub(super) radius_m: Option<f64>,
    pub(super) yaw: Option<f64>,
    pub(super) step_time_s: Option<f64>,
    pub(super) double_support_ratio: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct HeightTable {
    pub(super) from_step: usize,
    pub(super) dz_m: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PushTable {
    pub(super) time_s: f64,
    #[serde(rename = "impulse_Ns")]
    pub(super) impulse_ns: Option<f64>,
    pub(super) velocity_mps: Option<f64>,
    pub(super) direction: Option<String>,
    pub(super) direction_deg: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct BrakeTable {
    pub(super) time_s: f64,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct ControllerTable {
    pub(super) dcm_gain_per_s: Option<f64>,
    pub(super) height_kp_per_s2: Option<f64>,
    pub(super) height_kd_per_s: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct SimulationTable {
    pub(super) capture_steps: Option<usize>,
    pub(super) stop_speed_mps: Option<f64>,
    pub(super) max_hold_s: Option<f64>,
}

/// Locates errors in the scenario text.
pub(super) struct Loc<'a> {
    pub(super) text: &'a str,
    pub(super) path: &'a Path,
}

impl Loc<'_> {
    /// An error about `key` in table `table` (occurrence `occ` of an array of tables); the
    /// field is `table[occ].key` (or `table.key`, or `key` at the root).
    pub(super) fn err(
        &self,
        table: &str,
        occ: Option<usize>,
        key: &str,
        msg: impl Into<String>,
    ) -> InputError {
        let field = match (table.is_empty(), occ) {
            (true, _) => key.to_string(),
            (false, Some(i)) => format!("{table}[{i}].{key}"),
            (false, None) => format!("{table}.{key}"),
        };
        let mut e = InputError::field(field, msg).in_file(self.path);
        let line = key_line(self.text, table, occ.unwrap_or(0), key)
            .or_else(|| key_line(self.text, table, occ.unwrap_or(0), "kind"));
        if let Some(l) = line {
            e = e.at_line(l);
        }
        e
    }
}

pub(super) fn finite(
    loc: &Loc,
    table: &str,
    occ: Option<usize>,
    key: &str,
    v: f64,
) -> Result<f64, InputError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(loc.err(table, occ, key, format!("must be finite, got {}", num(v))))
    }
}

/// `v` within its documented `range` ([`check_in_range`]), located at `table[occ].key`.
pub(super) fn ranged(
    loc: &Loc,
    (table, occ, key): (&str, Option<usize>, &str),
    v: f64,
    range: Interval,
    unit: &str,
    what: &str,
) -> Result<f64, InputError> {
    check_in_range(key, v, range, unit, what).map_err(|e| loc.err(table, occ, key, e.message))
}

/// `n` within its documented range ([`check_count`]), located at `table[occ].key`.
pub(super) fn counted(
    loc: &Loc,
    (table, occ, key): (&str, Option<usize>, &str),
    n: usize,
    range: (usize, usize),
    what: &str,
) -> Result<usize, InputError> {
    check_count(key, n, range, what).map_err(|e| loc.err(table, occ, key, e.message))
}

pub(super) fn check_timing(
    loc: &Loc,
    table: &str,
    occ: Option<usize>,
    t: Option<f64>,
    r: Option<f64>,
    default: StepTiming,
) -> Result<StepTiming, InputError> {
    let step_time_s = match t {
        Some(t) => {
            let t = ranged(
                loc,
                (table, occ, "step_time_s"),
                t,
                STEP_TIME_RANGE_S,
                "s",
                "the step duration T",
            )?;
            let ms = t / TICK_S;
            if (ms - ms.round()).abs() > 1e-6 {
                return Err(loc.err(
                    table,
                    occ,
                    "step_time_s",
                    format!(
                        "must be a whole number of milliseconds (the simulation runs at 1 kHz), got {} s",
                        num(t)
                    ),
                ));
            }
            ms.round() * TICK_S
        }
        None => default.step_time_s,
    };
    let double_support_ratio = match r {
        Some(r) => ranged(
            loc,
            (table, occ, "double_support_ratio"),
            r,
            DOUBLE_SUPPORT_RATIO_RANGE,
            "",
            "T_d / T (eq. 18)",
        )?,
        None => default.double_support_ratio,
    };
    Ok(StepTiming {
        step_time_s,
        double_support_ratio,
    })
}
