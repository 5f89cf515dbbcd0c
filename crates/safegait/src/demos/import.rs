//! Demonstrations from a continuous walking log (`safegait demos import LOG --out DIR`).
//!
//! The log is a CSV file (the house format of [`crate::util::table`], with or without a
//! units line) with the columns
//!
//! * `t` (s), any origin, strictly increasing;
//! * `cx, cy, cz` (m), the CoM position, world frame;
//! * optionally `dcx, dcy, dcz` (m/s) and `ddcx, ddcy, ddcz` (m/s^2); what is missing is
//!   estimated by the local quadratic fit of [`super::estimate_derivatives`];
//! * the steps, either as contact flags per foot, `left_contact, right_contact`
//!   (`true`/`false` or `1`/`0`) with the feet's positions `left_x, left_y, left_z,
//!   right_x, right_y, right_z` (m) — the columns of `safegait walk`'s `trajectory.csv` —
//!   or in a separate footsteps file ([`read_footsteps`]); other columns are ignored.
//!
//! The log is cut into two-step cycles, one starting at the middle of every double support
//! `j` and ending at the middle of double support `j + 2`: the support foot of the first
//! step is the foot that landed at `j`, the previous foothold the other foot, the next
//! foothold the foot that lands at `j + 1`. Each cycle is expressed in its support foot's
//! frame (that foot at the origin in x, y and z, x along the walking direction
//! `d^{i+1} - d^{i-1}`), mirrored in y when the support foot is the left one (a set is
//! stored for right support), and resampled onto `[0, 2T]` of the robot's step time
//! (time-scaled: velocities by `D / 2T`, accelerations by its square, for a cycle of
//! duration `D`). A cycle is skipped, with the reason, when the log does not cover it, a
//! double support is cut by the log's start or end, the feet do not alternate, its duration
//! is more than the tolerance away from `2T`, or the log has a gap in it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::model::InputError;
use crate::model::robot::Side;
use crate::model::state::{Eta, mirror_eta};
use crate::model::toml_util::read_text;
use crate::util::table::read_records;

use super::csvfile::estimate_derivatives;
use super::{DERIVATIVE_WINDOW, DemoSet, Demonstration, GeneratorInfo};

/// The generator name in the manifest of an imported set.
pub const METHOD: &str = "import";

/// A walking log as read by [`read_log`].
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// The file.
    pub path: PathBuf,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// CoM state per sample (world frame); derivatives estimated where the log has none.
    pub eta: Vec<Eta>,
    /// Contact flags `[left, right]` per sample, if the log has them.
    pub contacts: Option<Vec<[bool; 2]>>,
    /// Foot positions `[left, right]` per sample, if the log has them.
    pub feet: Option<Vec<[[f64; 3]; 2]>>,
    /// Line of each sample in the file.
    pub lines: Vec<usize>,
    /// Line of the header row.
    pub header_line: usize,
    /// Which derivatives were estimated (`"dc"`, `"ddc"`).
    pub estimated: Vec<&'static str>,
}

/// One footstep: the time a foot touches down, where, and which foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footstep {
    /// Touchdown time (s).
    pub t: f64,
    /// Time the other foot lifts off, ending the double support (s), if known; otherwise
    /// the double support lasts `double_support_ratio * T`.
    pub liftoff: Option<f64>,
    /// Position of the foot (m, world frame).
    pub position: [f64; 3],
    /// Which foot.
    pub side: Side,
}

/// Settings of an import.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportSettings {
    /// Robot the log was recorded on (the manifest's `robot`).
    pub robot: String,
    /// Step time T of that robot (s): every cycle is resampled onto `[0, 2T]`.
    pub step_time_s: f64,
    /// Double-support share of T (for footsteps without lift-off times).
    pub double_support_ratio: f64,
    /// Sample interval of the demonstrations (s).
    pub dt_s: f64,
    /// Largest relative difference between a cycle's duration and `2T`.
    pub tolerance: f64,
}

impl ImportSettings {
    /// Defaults for a robot of step time `step_time_s`: 5 ms samples, 10 % tolerance.
    pub fn new(robot: &str, step_time_s: f64, double_support_ratio: f64) -> Self {
        ImportSettings {
            robot: robot.to_string(),
            step_time_s,
            double_support_ratio,
            dt_s: 0.005,
            tolerance: 0.1,
        }
    }
}

/// A cycle that was not imported, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    /// Number of the double support the cycle would start at (0 = the first in the log).
    pub cycle: usize,
    /// Its start time in the log (s), when known.
    pub start_s: Option<f64>,
    /// Why.
    pub reason: String,
}

/// A cycle that was imported.
#[derive(Debug, Clone, PartialEq)]
pub struct Kept {
    /// Number of the double support it starts at.
    pub cycle: usize,
    /// Name of the demonstration.
    pub name: String,
    /// Start time in the log (s).
    pub start_s: f64,
    /// Duration in the log (s), before time scaling.
    pub duration_s: f64,
    /// Support foot of the first step.
    pub support: Side,
}

/// The result of an import.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The demonstration set (right support).
    pub set: DemoSet,
    /// Cycles found (one per double support whose middle is known, and those cut).
    pub cycles_found: usize,
    /// Cycles imported.
    pub kept: Vec<Kept>,
    /// Cycles skipped, with the reason.
    pub skipped: Vec<Skipped>,
}

fn parse_bool(s: &str) -> Option<bool> {
    match s.trim().to_ascii_lowercase().as_str() {
        "true" | "1" | "1.0" | "yes" => Some(true),
        "false" | "0" | "0.0" | "no" => Some(false),
        _ => None,
    }
}

const POSITION: [&str; 3] = ["cx", "cy", "cz"];
const VELOCITY: [&str; 3] = ["dcx", "dcy", "dcz"];
const ACCELERATION: [&str; 3] = ["ddcx", "ddcy", "ddcz"];
const CONTACTS: [&str; 2] = ["left_contact", "right_contact"];
const FEET: [[&str; 3]; 2] = [
    ["left_x", "left_y", "left_z"],
    ["right_x", "right_y", "right_z"],
];

/// Read a walking log. Errors name the file, the line and the column.
pub fn read_log(path: &Path) -> Result<Log, InputError> {
    let text = read_text(path)?;
    parse_log(&text)
        .map(|mut l| {
            l.path = path.to_path_buf();
            l
        })
        .map_err(|e| e.in_file(path))
}

/// Column index of each name in `want` in `header`, all or none (`Err` names the first
/// missing one when only some are there).
fn group(header: &[String], want: &[&str], line: usize) -> Result<Option<Vec<usize>>, InputError> {
    let idx: Vec<Option<usize>> = want
        .iter()
        .map(|w| header.iter().position(|h| h == w))
        .collect();
    if idx.iter().all(|i| i.is_none()) {
        return Ok(None);
    }
    if let Some(k) = idx.iter().position(|i| i.is_none()) {
        return Err(InputError::field(
            want[k],
            format!(
                "missing column {:?}: give all of {} or none",
                want[k],
                want.join(", ")
            ),
        )
        .at_line(line));
    }
    Ok(Some(idx.into_iter().flatten().collect()))
}

/// Parse the text of a walking log ([`read_log`]; no file attached to errors).
pub fn parse_log(text: &str) -> Result<Log, InputError> {
    let records = read_records(text).map_err(|(line, msg)| {
        InputError::new(format!("not readable as CSV: {msg}")).at_line(line)
    })?;
    let Some((head, rows)) = records.split_first() else {
        return Err(InputError::new(
            "empty file: expected a header row with t, cx, cy, cz and the steps",
        ));
    };
    let header: Vec<String> = head
        .fields
        .iter()
        .map(|h| h.trim_matches('"').to_string())
        .collect();
    let hl = head.line;
    let Some(t_col) = header.iter().position(|h| h == "t") else {
        return Err(InputError::field("t", "missing column \"t\" (time, s)").at_line(hl));
    };
    let pos = group(&header, &POSITION, hl)?.ok_or_else(|| {
        InputError::field("cx", "missing columns cx, cy, cz (CoM position, m)").at_line(hl)
    })?;
    let vel = group(&header, &VELOCITY, hl)?;
    let acc = group(&header, &ACCELERATION, hl)?;
    let contacts = group(&header, &CONTACTS, hl)?;
    let feet = match (group(&header, &FEET[0], hl)?, group(&header, &FEET[1], hl)?) {
        (Some(l), Some(r)) => Some([l, r]),
        (None, None) => None,
        (Some(_), None) => {
            return Err(InputError::field(
                "right_x",
                "missing column \"right_x\": give both feet's positions",
            )
            .at_line(hl));
        }
        (None, Some(_)) => {
            return Err(InputError::field(
                "left_x",
                "missing column \"left_x\": give both feet's positions",
            )
            .at_line(hl));
        }
    };
    if contacts.is_some() && feet.is_none() {
        return Err(InputError::field(
            "left_x",
            "contact flags need the feet's positions too (left_x, left_y, left_z, right_x, right_y, right_z)",
        )
        .at_line(hl));
    }
    let mut t = Vec::with_capacity(rows.len());
    let mut eta = Vec::with_capacity(rows.len());
    let mut cflags = Vec::new();
    let mut fpos = Vec::new();
    let mut lines = Vec::with_capacity(rows.len());
    for rec in rows {
        let line = rec.line;
        let get = |i: usize| -> Result<f64, InputError> {
            let name = &header[i];
            let raw = rec.fields.get(i).ok_or_else(|| {
                InputError::field(
                    name.clone(),
                    format!(
                        "missing field: expected {} fields as in the header on line {hl}, got {}",
                        header.len(),
                        rec.fields.len()
                    ),
                )
                .at_line(line)
            })?;
            let v: f64 = raw.parse().map_err(|_| {
                InputError::field(
                    name.clone(),
                    format!("column {}: expected a number, got {raw:?}", i + 1),
                )
                .at_line(line)
            })?;
            if !v.is_finite() {
                return Err(InputError::field(
                    name.clone(),
                    format!("column {}: must be a finite number, got {raw}", i + 1),
                )
                .at_line(line));
            }
            Ok(v)
        };
        let tk = get(t_col)?;
        if let Some(&prev) = t.last()
            && tk <= prev
        {
            return Err(InputError::field(
                "t",
                format!("time must increase strictly: {tk} s after {prev} s"),
            )
            .at_line(line));
        }
        let mut e = Eta::zeros();
        for a in 0..3 {
            e[a] = get(pos[a])?;
            if let Some(v) = &vel {
                e[3 + a] = get(v[a])?;
            }
            if let Some(v) = &acc {
                e[6 + a] = get(v[a])?;
            }
        }
        if let Some(c) = &contacts {
            let mut flags = [false; 2];
            for k in 0..2 {
                let raw = rec.fields.get(c[k]).map(|s| s.as_str()).unwrap_or("");
                flags[k] = parse_bool(raw).ok_or_else(|| {
                    InputError::field(
                        CONTACTS[k],
                        format!(
                            "column {}: expected true/false (or 1/0), got {raw:?}",
                            c[k] + 1
                        ),
                    )
                    .at_line(line)
                })?;
            }
            cflags.push(flags);
        }
        if let Some(fc) = &feet {
            let mut p = [[0.0; 3]; 2];
            for k in 0..2 {
                for a in 0..3 {
                    p[k][a] = get(fc[k][a])?;
                }
            }
            fpos.push(p);
        }
        t.push(tk);
        eta.push(e);
        lines.push(line);
    }
    if t.len() < DERIVATIVE_WINDOW {
        return Err(InputError::new(format!(
            "a log needs at least {DERIVATIVE_WINDOW} samples, got {}",
            t.len()
        )));
    }
    let mut estimated = Vec::new();
    if vel.is_none() {
        estimated.push("dc");
    }
    if acc.is_none() {
        estimated.push("ddc");
    }
    for a in 0..3 {
        if vel.is_none() || acc.is_none() {
            let x: Vec<f64> = eta.iter().map(|e| e[a]).collect();
            let (v, ac) = estimate_derivatives(&t, &x, DERIVATIVE_WINDOW)?;
            for (k, e) in eta.iter_mut().enumerate() {
                if vel.is_none() {
                    e[3 + a] = v[k];
                }
                if acc.is_none() {
                    e[6 + a] = if vel.is_none() { ac[k] } else { f64::NAN };
                }
            }
            if acc.is_none() && vel.is_some() {
                let dv: Vec<f64> = eta.iter().map(|e| e[3 + a]).collect();
                let (a2, _) = estimate_derivatives(&t, &dv, DERIVATIVE_WINDOW)?;
                for (k, e) in eta.iter_mut().enumerate() {
                    e[6 + a] = a2[k];
                }
            }
        }
    }
    Ok(Log {
        path: PathBuf::new(),
        t,
        eta,
        contacts: contacts.map(|_| cflags),
        feet: feet.map(|_| fpos),
        lines,
        header_line: hl,
        estimated,
    })
}

/// Read a footsteps file: CSV with `t` (touchdown, s), `x, y, z` (m), `side`
/// (`left`/`right`) and optionally `liftoff` (s, when the other foot lifts off). Errors
/// name the file, the line and the column.
pub fn read_footsteps(path: &Path) -> Result<Vec<Footstep>, InputError> {
    let text = read_text(path)?;
    parse_footsteps(&text).map_err(|e| e.in_file(path))
}

/// Parse the text of a footsteps file ([`read_footsteps`]).
pub fn parse_footsteps(text: &str) -> Result<Vec<Footstep>, InputError> {
    let records = read_records(text).map_err(|(line, msg)| {
        InputError::new(format!("not readable as CSV: {msg}")).at_line(line)
    })?;
    let Some((head, rows)) = records.split_first() else {
        return Err(InputError::new(
            "empty file: expected a header row t,x,y,z,side",
        ));
    };
    let header: Vec<String> = head.fields.clone();
    let col = |n: &str| header.iter().position(|h| h == n);
    let mut idx = [0usize; 5];
    for (k, n) in ["t", "x", "y", "z", "side"].iter().enumerate() {
        idx[k] = col(n).ok_or_else(|| {
            InputError::field(
                *n,
                format!("missing column {n:?}: expected t,x,y,z,side[,liftoff]"),
            )
            .at_line(head.line)
        })?;
    }
    let lift = col("liftoff");
    let mut out: Vec<Footstep> = Vec::new();
    for rec in rows {
        let num = |i: usize| -> Result<f64, InputError> {
            let raw = rec.fields.get(i).map(|s| s.as_str()).unwrap_or("");
            raw.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    InputError::field(
                        header[i].clone(),
                        format!("expected a finite number, got {raw:?}"),
                    )
                    .at_line(rec.line)
                })
        };
        let side_raw = rec.fields.get(idx[4]).map(|s| s.as_str()).unwrap_or("");
        let side = match side_raw {
            "left" => Side::Left,
            "right" => Side::Right,
            other => {
                return Err(InputError::field(
                    "side",
                    format!("expected left or right, got {other:?}"),
                )
                .at_line(rec.line));
            }
        };
        let t = num(idx[0])?;
        if let Some(prev) = out.last()
            && t <= prev.t
        {
            return Err(InputError::field(
                "t",
                format!(
                    "touchdown times must increase strictly: {t} s after {} s",
                    prev.t
                ),
            )
            .at_line(rec.line));
        }
        let liftoff = match lift {
            Some(i) if rec.fields.get(i).is_some_and(|s| !s.is_empty()) => Some(num(i)?),
            _ => None,
        };
        out.push(Footstep {
            t,
            liftoff,
            position: [num(idx[1])?, num(idx[2])?, num(idx[3])?],
            side,
        });
    }
    Ok(out)
}

/// A double support found in the log.
#[derive(Debug, Clone, Copy)]
struct DoubleSupport {
    /// Its middle (s), unless cut by the log's start or end.
    middle: Option<f64>,
    /// The foot that landed (the support foot of the step that follows), if known.
    landed: Option<Side>,
    /// Where the landed foot is.
    landed_at: [f64; 3],
    /// Where the other foot is.
    other_at: [f64; 3],
    /// Why the middle is unknown.
    cut: Option<&'static str>,
}

fn side_index(s: Side) -> usize {
    match s {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// The double supports of a log with contact flags.
fn from_contacts(log: &Log, flags: &[[bool; 2]], feet: &[[[f64; 3]; 2]]) -> Vec<DoubleSupport> {
    let n = flags.len();
    let mut out = Vec::new();
    let mut k = 0;
    while k < n {
        if !(flags[k][0] && flags[k][1]) {
            k += 1;
            continue;
        }
        let a = k;
        while k < n && flags[k][0] && flags[k][1] {
            k += 1;
        }
        let b = k - 1;
        let landed = if a == 0 {
            None
        } else if !flags[a - 1][0] {
            Some(Side::Left)
        } else if !flags[a - 1][1] {
            Some(Side::Right)
        } else {
            None
        };
        let cut = if a == 0 {
            Some("the log starts inside this double support: its middle is unknown")
        } else if k >= n {
            Some("the log ends inside this double support: its middle is unknown")
        } else {
            None
        };
        let l = landed.map(side_index).unwrap_or(1);
        out.push(DoubleSupport {
            middle: cut.is_none().then(|| 0.5 * (log.t[a] + log.t[b])),
            landed,
            landed_at: feet[b][l],
            other_at: feet[b][1 - l],
            cut,
        });
    }
    out
}

/// The double supports of footsteps.
fn from_footsteps(steps: &[Footstep], settings: &ImportSettings, log: &Log) -> Vec<DoubleSupport> {
    let ds = settings.double_support_ratio * settings.step_time_s;
    let (t0, t1) = (log.t[0], log.t[log.t.len() - 1]);
    steps
        .iter()
        .enumerate()
        .map(|(j, s)| {
            let end = s.liftoff.unwrap_or(s.t + ds);
            let prev = j.checked_sub(1).map(|p| steps[p]);
            let cut = if prev.is_none() {
                Some("the first footstep has no previous foothold")
            } else if s.t < t0 || end > t1 {
                Some("this double support is outside the log")
            } else {
                None
            };
            DoubleSupport {
                middle: cut.is_none().then_some(0.5 * (s.t + end)),
                landed: Some(s.side),
                landed_at: s.position,
                other_at: prev.map(|p| p.position).unwrap_or(s.position),
                cut,
            }
        })
        .collect()
}

/// Linear interpolation of the log's state at time `tau` (inside the log).
fn state_at(log: &Log, tau: f64) -> Eta {
    let t = &log.t;
    let k = t.partition_point(|&x| x <= tau).clamp(1, t.len() - 1);
    let (ta, tb) = (t[k - 1], t[k]);
    let w = ((tau - ta) / (tb - ta)).clamp(0.0, 1.0);
    log.eta[k - 1] * (1.0 - w) + log.eta[k] * w
}

/// Cut `log` into demonstrations ([module docs](self)). `footsteps` replaces the log's
/// contact flags. `progress(done, total)` is called after every cycle.
pub fn import(
    log: &Log,
    footsteps: Option<&[Footstep]>,
    settings: &ImportSettings,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Imported, InputError> {
    let tt = settings.step_time_s;
    if !(tt.is_finite() && tt > 0.0) {
        return Err(InputError::field(
            "step_time_s",
            format!("must be positive, got {tt}"),
        ));
    }
    if !(settings.dt_s.is_finite() && settings.dt_s > 0.0 && settings.dt_s <= tt / 10.0) {
        return Err(InputError::field(
            "dt",
            format!(
                "the sample interval must be positive and at most T/10 = {} s, got {}",
                tt / 10.0,
                settings.dt_s
            ),
        ));
    }
    let ds: Vec<DoubleSupport> = match (footsteps, &log.contacts, &log.feet) {
        (Some(steps), _, _) => from_footsteps(steps, settings, log),
        (None, Some(flags), Some(feet)) => from_contacts(log, flags, feet),
        _ => {
            return Err(InputError::field(
                "left_contact",
                "the log has no contact flags (left_contact, right_contact with the feet's positions left_x ... right_z) and no footsteps file was given: the steps cannot be found",
            )
            .at_line(log.header_line)
            .in_file(&log.path));
        }
    };
    let median_dt = {
        let mut d: Vec<f64> = log.t.windows(2).map(|w| w[1] - w[0]).collect();
        d.sort_by(f64::total_cmp);
        d.get(d.len() / 2).copied().unwrap_or(0.0)
    };
    let n_samples = (2.0 * tt / settings.dt_s).round() as usize;
    let mut kept = Vec::new();
    let mut skipped = Vec::new();
    let mut demos = Vec::new();
    let mut meta = Vec::new();
    let total = ds.len();
    for j in 0..ds.len() {
        progress(j, total);
        let d0 = ds[j];
        let skip = |reason: String, skipped: &mut Vec<Skipped>| {
            skipped.push(Skipped {
                cycle: j,
                start_s: d0.middle,
                reason,
            });
        };
        if let Some(c) = d0.cut {
            skip(c.to_string(), &mut skipped);
            continue;
        }
        let (Some(m0), Some(side)) = (d0.middle, d0.landed) else {
            skip("no foot landed at this double support".into(), &mut skipped);
            continue;
        };
        let (Some(d1), Some(d2)) = (ds.get(j + 1), ds.get(j + 2)) else {
            skip(
                "the log has no double support two steps later (the walk ends or stops here)"
                    .into(),
                &mut skipped,
            );
            continue;
        };
        let (Some(m2), Some(side1)) = (d2.middle, d1.landed) else {
            skip(
                "a double support of the cycle is cut by the end of the log".into(),
                &mut skipped,
            );
            continue;
        };
        if side1 == side || d2.landed != Some(side) {
            skip(
                "the feet do not alternate in this cycle".into(),
                &mut skipped,
            );
            continue;
        }
        let dur = m2 - m0;
        if ((dur - 2.0 * tt) / (2.0 * tt)).abs() > settings.tolerance {
            skip(
                format!(
                    "lasts {dur:.3} s, more than {:.0} % from 2T = {:.3} s",
                    settings.tolerance * 100.0,
                    2.0 * tt
                ),
                &mut skipped,
            );
            continue;
        }
        let (ka, kb) = (
            log.t.partition_point(|&x| x < m0),
            log.t.partition_point(|&x| x <= m2),
        );
        if ka == 0 || kb >= log.t.len() {
            skip(
                "the log does not cover the whole cycle".into(),
                &mut skipped,
            );
            continue;
        }
        if let Some(w) = log.t[ka - 1..=kb]
            .windows(2)
            .find(|w| w[1] - w[0] > 5.0 * median_dt)
        {
            skip(
                format!(
                    "the log has a gap of {:.3} s at t = {:.3} s",
                    w[1] - w[0],
                    w[0]
                ),
                &mut skipped,
            );
            continue;
        }
        // The support foot's frame: its position at the origin, x along d^{i+1} - d^{i-1}.
        let origin = d0.landed_at;
        let (prev, next) = (d0.other_at, d1.landed_at);
        let (hx, hy) = (next[0] - prev[0], next[1] - prev[1]);
        let heading = if hx.hypot(hy) > 1e-6 {
            hy.atan2(hx)
        } else {
            0.0
        };
        let (cs, sn) = (heading.cos(), heading.sin());
        let scale = dur / (2.0 * tt);
        let mut t = Vec::with_capacity(n_samples + 1);
        let mut eta = Vec::with_capacity(n_samples + 1);
        for k in 0..=n_samples {
            let tk = if k == n_samples {
                2.0 * tt
            } else {
                k as f64 * settings.dt_s
            };
            let w = state_at(log, m0 + tk * scale);
            let mut e = Eta::zeros();
            for (o, sc) in [(0usize, 1.0), (3, scale), (6, scale * scale)] {
                let (x, y) = if o == 0 {
                    (w[0] - origin[0], w[1] - origin[1])
                } else {
                    (w[o], w[o + 1])
                };
                e[o] = sc * (cs * x + sn * y);
                e[o + 1] = sc * (-sn * x + cs * y);
                e[o + 2] = sc * if o == 0 { w[2] - origin[2] } else { w[o + 2] };
            }
            if side == Side::Left {
                e = mirror_eta(&e);
            }
            t.push(tk);
            eta.push(e);
        }
        let name = format!("cycle_{j:03}");
        let mut m = BTreeMap::new();
        m.insert("start_s".to_string(), m0);
        m.insert("duration_s".to_string(), dur);
        m.insert(
            "mirrored".to_string(),
            if side == Side::Left { 1.0 } else { 0.0 },
        );
        m.insert("heading_rad".to_string(), heading);
        meta.push(m);
        kept.push(Kept {
            cycle: j,
            name: name.clone(),
            start_s: m0,
            duration_s: dur,
            support: side,
        });
        demos.push(Demonstration { name, t, eta });
    }
    progress(total, total);
    let mut parameters = BTreeMap::new();
    parameters.insert("step_time_s".to_string(), tt);
    parameters.insert("dt_s".to_string(), settings.dt_s);
    parameters.insert("tolerance".to_string(), settings.tolerance);
    parameters.insert(
        "double_support_ratio".to_string(),
        settings.double_support_ratio,
    );
    parameters.insert("cycles_found".to_string(), ds.len() as f64);
    parameters.insert("cycles_skipped".to_string(), skipped.len() as f64);
    let source = log
        .path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "log".into());
    let mut transforms = vec![format!(
        "cut from the log {source} at the middle of every double support, support-foot frame, left-support cycles mirrored, resampled onto [0, 2T]"
    )];
    if !log.estimated.is_empty() {
        transforms.push(format!(
            "{} estimated from the log by a local quadratic fit",
            log.estimated.join(" and ")
        ));
    }
    if footsteps.is_some() {
        transforms.push("steps from a footsteps file".into());
    }
    let set = DemoSet {
        source_robot: settings.robot.clone(),
        step_time_s: tt,
        support: Side::Right,
        demos,
        generator: Some(GeneratorInfo {
            method: METHOD.into(),
            seed: 0,
            parameters,
            demos: meta,
            transforms,
        }),
    };
    Ok(Imported {
        set,
        cycles_found: ds.len(),
        kept,
        skipped,
    })
}
