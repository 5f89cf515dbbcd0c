//! What happens during the walk and how it is simulated: `[simulation]`, `[[push]]`,
//! `[brake]` and `[controller]`.

use crate::model::InputError;
use crate::sim::controller::Gains;
use crate::sim::push::{Push, PushDirection, PushSize};

use super::SimSettings;
use crate::model::limits::{
    CAPTURE_STEPS, DCM_GAIN_RANGE_PER_S, DIRECTION_RANGE_DEG, HEIGHT_KD_RANGE_PER_S,
    HEIGHT_KP_RANGE_PER_S2, IMPULSE_RANGE_NS, MAX_HOLD_RANGE_S, PUSH_VELOCITY_RANGE_MPS,
    STOP_SPEED_RANGE_MPS,
};
use crate::model::num;

use super::file::{BrakeTable, ControllerTable, Loc, PushTable, SimulationTable, counted, ranged};

/// The `[simulation]` table.
pub(super) fn sim(simt: Option<SimulationTable>, loc: &Loc) -> Result<SimSettings, InputError> {
    // Simulation settings (needed for the push window).
    let simt = simt.unwrap_or_default();
    let sim = SimSettings {
        capture_steps: match simt.capture_steps {
            Some(n) => counted(
                loc,
                ("simulation", None, "capture_steps"),
                n,
                CAPTURE_STEPS,
                "the steps N of the fall detector's capture regions",
            )?,
            None => 3,
        },
        stop_speed_mps: match simt.stop_speed_mps {
            Some(v) => ranged(
                loc,
                ("simulation", None, "stop_speed_mps"),
                v,
                STOP_SPEED_RANGE_MPS,
                "m/s",
                "the stop speed",
            )?,
            None => 1e-3,
        },
        max_hold_s: match simt.max_hold_s {
            Some(v) => ranged(
                loc,
                ("simulation", None, "max_hold_s"),
                v,
                MAX_HOLD_RANGE_S,
                "s",
                "the wait for the stop",
            )?,
            None => 3.0,
        },
    };

    Ok(sim)
}

/// The `[[push]]` tables, sorted by time (`walk_end` and `max_hold_s` bound their times).
pub(super) fn pushes(
    push: &[PushTable],
    loc: &Loc,
    walk_end: f64,
    sim: &SimSettings,
    mass_kg: Option<f64>,
) -> Result<Vec<Push>, InputError> {
    // Events.
    let mut pushes = Vec::new();
    for (i, p) in push.iter().enumerate() {
        if !p.time_s.is_finite() || p.time_s < 0.0 {
            return Err(loc.err(
                "push",
                Some(i),
                "time_s",
                format!(
                    "a push must happen at a time t >= 0 s (the walk starts at t = 0), got {}",
                    num(p.time_s)
                ),
            ));
        }
        let horizon = walk_end + sim.max_hold_s;
        if p.time_s > horizon {
            return Err(loc.err(
                "push",
                Some(i),
                "time_s",
                format!("a push at t = {} s comes after the simulation ends (at most {horizon:.3} s: the walk ends at {walk_end:.3} s, plus max_hold_s)", num(p.time_s)),
            ));
        }
        let size = match (p.impulse_ns, p.velocity_mps) {
            (Some(j), None) => {
                ranged(
                    loc,
                    ("push", Some(i), "impulse_Ns"),
                    j,
                    IMPULSE_RANGE_NS,
                    "N s",
                    "the impulse",
                )?;
                if mass_kg.is_none() {
                    return Err(loc.err(
                        "push",
                        Some(i),
                        "impulse_Ns",
                        "an impulse needs the robot's mass: set mass_kg at the top of the scenario (or give velocity_mps)",
                    ));
                }
                PushSize::ImpulseNs(j)
            }
            (None, Some(v)) => {
                ranged(
                    loc,
                    ("push", Some(i), "velocity_mps"),
                    v,
                    PUSH_VELOCITY_RANGE_MPS,
                    "m/s",
                    "the velocity change",
                )?;
                PushSize::VelocityMps(v)
            }
            _ => {
                return Err(loc.err(
                    "push",
                    Some(i),
                    "time_s",
                    "give exactly one of impulse_Ns (N s) or velocity_mps (m/s)",
                ));
            }
        };
        let direction = match (&p.direction, p.direction_deg) {
            (Some(name), None) => PushDirection::from_name(name).ok_or_else(|| {
                loc.err(
                    "push",
                    Some(i),
                    "direction",
                    format!("unknown direction {name:?}; expected forward, backward, left, right (or direction_deg)"),
                )
            })?,
            (None, Some(d)) => PushDirection::Degrees(ranged(
                loc,
                ("push", Some(i), "direction_deg"),
                d,
                DIRECTION_RANGE_DEG,
                "deg",
                "the direction",
            )?),
            _ => {
                return Err(loc.err(
                    "push",
                    Some(i),
                    "time_s",
                    "give exactly one of direction (forward, backward, left, right) or direction_deg",
                ));
            }
        };
        pushes.push(Push {
            time_s: p.time_s,
            size,
            direction,
        });
    }
    // Stable sort: equal times keep file order.
    pushes.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(pushes)
}

/// The `[brake]` table (`last_start`: when the last plan, which stops anyway, starts).
pub(super) fn brake(
    brake: Option<&BrakeTable>,
    loc: &Loc,
    last_start: f64,
) -> Result<Option<f64>, InputError> {
    let brake_time_s = match brake {
        Some(b) => {
            if !b.time_s.is_finite() || b.time_s < 0.0 {
                return Err(loc.err(
                    "brake",
                    None,
                    "time_s",
                    format!(
                        "the brake must happen at a time t >= 0 s, got {}",
                        num(b.time_s)
                    ),
                ));
            }
            if b.time_s >= last_start {
                return Err(loc.err(
                    "brake",
                    None,
                    "time_s",
                    format!(
                        "a brake at t = {} s has no effect: the last plan (which stops anyway) starts at {last_start:.3} s",
                        num(b.time_s)
                    ),
                ));
            }
            Some(b.time_s)
        }
        None => None,
    };

    Ok(brake_time_s)
}

/// The `[controller]` table.
pub(super) fn gains(ct: Option<ControllerTable>, loc: &Loc) -> Result<Gains, InputError> {
    let ct = ct.unwrap_or_default();
    let dg = Gains::default();
    let gains = Gains {
        dcm_per_s: match ct.dcm_gain_per_s {
            Some(v) => ranged(
                loc,
                ("controller", None, "dcm_gain_per_s"),
                v,
                DCM_GAIN_RANGE_PER_S,
                "1/s",
                "the DCM gain",
            )?,
            None => dg.dcm_per_s,
        },
        height_kp: match ct.height_kp_per_s2 {
            Some(v) => ranged(
                loc,
                ("controller", None, "height_kp_per_s2"),
                v,
                HEIGHT_KP_RANGE_PER_S2,
                "1/s^2",
                "the height stiffness",
            )?,
            None => dg.height_kp,
        },
        height_kd: match ct.height_kd_per_s {
            Some(v) => ranged(
                loc,
                ("controller", None, "height_kd_per_s"),
                v,
                HEIGHT_KD_RANGE_PER_S,
                "1/s",
                "the height damping",
            )?,
            None => dg.height_kd,
        },
    };

    Ok(gains)
}
