//! The plots of one plan (Section VII-B): demonstrations with the GMM (Fig. 7), the CoM with
//! the GMR reference and the desired points (Fig. 8), the DCM inside its capture regions
//! (Fig. 9), and the implied CoP inside the support region with a top view.
//!
//! Each figure is built from panel builders that are public so that other reports (walking
//! simulation, baseline comparison) can reuse them or put their own curves next to them:
//! build a panel here, add items with the [`Panel`] methods, and lay panels out in a
//! [`Figure`].

use crate::constraints::{Phase, dcm};
use crate::learn::skill::Skill;
use crate::plan::{Frame, Plan};

use super::figure::{Coord, Figure, HAlign, Marker, Panel, Shape, Stroke, VAlign};
use super::style::{self, alpha, opaque};

/// Axis names by index.
const AXES: [&str; 3] = ["x", "y", "z"];

/// Legend texts shared by every figure (one text per quantity).
pub mod labels {
    /// The planned CoM.
    pub const COM: &str = "CoM (LC-KMP plan)";
    /// GMR mean.
    pub const REFERENCE: &str = "GMR reference mean";
    /// GMR band.
    pub const REFERENCE_BAND: &str = "GMR reference ±2σ";
    /// Desired points of Section VI.
    pub const DESIRED: &str = "desired points (t = 0, T/2, T, 2T)";
    /// True DCM.
    pub const DCM: &str = "true DCM ξ (ω of eq. 8)";
    /// DCM at the omega bounds.
    pub const DCM_OMEGA: &str = "ξ between ω bounds (eq. 11)";
    /// Lower capture bound.
    pub const LOWER: &str = "lower capture bound (eqs. 19–22)";
    /// Upper capture bound.
    pub const UPPER: &str = "upper capture bound (eqs. 19–22)";
    /// Desired DCM of the second step.
    pub const DESIRED_DCM: &str = "desired DCM dⁱ⁺¹ (2nd step)";
    /// Implied CoP.
    pub const COP: &str = "implied CoP (eq. 7)";
    /// Support extent.
    pub const SUPPORT: &str = "support region extent";
    /// DS hull.
    pub const HULL: &str = "double-support hull";
    /// CoP margin.
    pub const COP_MARGIN: &str = "CoP margin to the support boundary";
    /// Margin zero.
    pub const SUPPORT_EDGE: &str = "support boundary (margin 0)";
    /// Demonstrations.
    pub const DEMOS: &str = "demonstrations";
    /// GMM.
    pub const GMM: &str = "GMM components (2σ of (t, c) marginal)";
}

/// The four gait phases of a plan as `(name, start, end, double support)`, for
/// [`Panel::phases`].
pub fn plan_phases(plan: &Plan) -> Vec<(String, f64, f64, bool)> {
    Phase::ALL
        .iter()
        .map(|&p| {
            let s = plan.constraints().phases.span(p);
            let name = match p {
                Phase::Ds1 => "1st DS",
                Phase::Ss1 => "1st SS",
                Phase::Ds2 => "2nd DS",
                Phase::Ss2 => "2nd SS",
            };
            (name.to_string(), s.min, s.max, p.is_double())
        })
        .collect()
}

/// One line of context for plan figures: footholds, support side, formulation.
pub fn plan_subtitle(plan: &Plan) -> String {
    let f = &plan.footholds;
    let p = |v: &nalgebra::Vector3<f64>| format!("({:.2}, {:.2}, {:.2})", v.x, v.y, v.z);
    format!(
        "world frame · footholds previous {} current {} next {} m · {} support · formulation {}",
        p(&f.previous),
        p(&f.current),
        p(&f.next),
        f.support.name(),
        plan.report.formulation
    )
}

/// The samples of a plan mapped by `f(t, eta)`.
fn series(plan: &Plan, f: impl Fn(f64, &crate::model::state::Eta) -> f64) -> Vec<(f64, f64)> {
    plan.times()
        .iter()
        .zip(&plan.samples)
        .map(|(&t, e)| (t, f(t, e)))
        .collect()
}

/// The times of `phase` on the plan's grid, with the phase's exact ends added, so that a
/// per-phase curve starts and stops at the phase boundaries.
fn phase_times(plan: &Plan, phase: Phase) -> Vec<f64> {
    let s = plan.constraints().phases.span(phase);
    let mut ts = vec![s.min];
    ts.extend(
        plan.times()
            .iter()
            .copied()
            .filter(|&t| t > s.min + 1e-9 && t < s.max - 1e-9),
    );
    ts.push(s.max);
    ts
}

/// Fig. 7, one axis: the demonstrations' `c_gamma` against time (canonical frame) and the
/// GMM components as 2-sigma ellipses of their (t, c_gamma) marginals.
pub fn demos_panel(skill: &Skill, axis: usize) -> Panel {
    let axis = axis.min(2);
    let a = AXES[axis];
    let mut p = Panel::new(
        format!("CoM {a}: demonstrations and GMM"),
        "t (s)",
        format!("c_{a} (m)"),
    );
    let demo_stroke = Stroke::new(alpha(style::DEMO, 0.85), 1, super::figure::Dash::Solid);
    for d in &skill.demos().demos {
        let pts = d.t.iter().zip(&d.eta).map(|(&t, e)| (t, e[axis])).collect();
        p.line(labels::DEMOS, pts, demo_stroke);
    }
    let gmm = skill.gmm();
    let g = 1 + axis;
    for ((prior, mean), cov) in gmm.priors.iter().zip(&gmm.means).zip(&gmm.covariances) {
        if *prior <= 0.0 || mean.len() <= g || cov.nrows() <= g || cov.ncols() <= g {
            continue;
        }
        let c = [[cov[(0, 0)], cov[(0, g)]], [cov[(g, 0)], cov[(g, g)]]];
        if p.ellipse(
            labels::GMM,
            (mean[0], mean[g]),
            c,
            2.0,
            Some(alpha(style::GMM, 0.08)),
            Some(Stroke::new(
                opaque(style::GMM),
                2,
                super::figure::Dash::Solid,
            )),
        ) {
            p.markers(
                "",
                vec![(mean[0], mean[g])],
                Marker::new(Shape::Cross, 4, opaque(style::GMM), false),
            );
        }
    }
    p.y_pad = (0.08, 0.08);
    p
}

/// Fig. 7: the demonstrations and the GMM, `c_x`, `c_y`, `c_z` against time.
pub fn demos_figure(skill: &Skill) -> Figure {
    let set = skill.demos();
    let active = skill.gmm().priors.iter().filter(|&&p| p > 0.0).count();
    let mut f = Figure::new(
        "Demonstrations and GMM — canonical frame (right support foot d\u{2071} at the origin), cf. Fig. 7",
        1500,
        560,
    );
    f.subtitle(format!(
        "{} demonstrations ({}, T = {:.2} s), {} GMM components over (t, η); ellipses: 2σ of each component's (t, c) marginal",
        set.demos.len(),
        set.source_robot,
        set.step_time_s,
        active
    ));
    f.row(1.0, (0..3).map(|a| demos_panel(skill, a)).collect());
    f
}

/// Fig. 8, one axis: the planned CoM position (`order` 0) or velocity (`order` 1) along
/// `axis`, the GMR reference mean with a +-2 sigma band (mapped to the world frame), the
/// desired points as circles, and the gait phases.
pub fn com_panel(skill: &Skill, plan: &Plan, axis: usize, order: usize) -> Panel {
    let axis = axis.min(2);
    let order = order.min(2);
    let a = AXES[axis];
    let idx = 3 * order + axis;
    let (what, sym, unit) = match order {
        0 => ("position", format!("c_{a}"), "m"),
        1 => ("velocity", format!("ċ_{a}"), "m/s"),
        _ => ("acceleration", format!("c̈_{a}"), "m/s²"),
    };
    let mut p = Panel::new(
        format!("CoM {what} {a}"),
        "t (s)",
        format!("{sym} ({unit})"),
    );
    p.phases(&plan_phases(plan));
    let frame = Frame::of(&plan.footholds);
    let r = skill.reference();
    let mut band = Vec::with_capacity(r.len());
    let mut mean = Vec::with_capacity(r.len());
    for ((&t, m), c) in r.t.iter().zip(&r.mean).zip(&r.cov) {
        let mw = frame.to_world(m)[idx];
        let var = c[(idx, idx)];
        let sd = if var >= 0.0 { var.sqrt() } else { f64::NAN };
        band.push((t, mw - 2.0 * sd, mw + 2.0 * sd));
        mean.push((t, mw));
    }
    p.band(labels::REFERENCE_BAND, band, style::reference_band());
    p.line(labels::REFERENCE, mean, style::reference_line());
    p.line(
        labels::COM,
        series(plan, |_, e| e[idx]),
        style::main_line(style::COM),
    );
    p.markers(
        labels::DESIRED,
        plan.desired.iter().map(|d| (d.t, d.eta[idx])).collect(),
        style::desired_marker(),
    );
    p
}

/// Fig. 8: CoM position (top row) and velocity (bottom row) in x, y, z.
pub fn com_figure(skill: &Skill, plan: &Plan) -> Figure {
    let mut f = Figure::new(
        "Adapted CoM trajectory with 3-D capturability, GMR reference and desired points — cf. Fig. 8",
        1500,
        940,
    );
    f.subtitle(plan_subtitle(plan));
    f.row(1.0, (0..3).map(|a| com_panel(skill, plan, a, 0)).collect());
    f.row(1.0, (0..3).map(|a| com_panel(skill, plan, a, 1)).collect());
    f
}

/// Fig. 9, one horizontal axis (0 = x, 1 = y): the true DCM (eq. 9 with the omega of
/// eq. 8), the DCM range over the omega bounds (eq. 11), the lower and upper capture bounds
/// of each phase (eqs. 19-22, continuous within a phase, jumping between phases), the
/// desired DCM over the second step (the next foothold, dotted) and the phases.
pub fn dcm_panel(plan: &Plan, axis: usize) -> Panel {
    let axis = axis.min(1);
    let a = AXES[axis];
    let mut p = Panel::new(
        format!("DCM {a} and capture region"),
        "t (s)",
        format!("ξ_{a} (m)"),
    );
    p.phases(&plan_phases(plan));
    let c = plan.constraints();
    let mut lower = Vec::new();
    let mut upper = Vec::new();
    for phase in Phase::ALL {
        let ts = phase_times(plan, phase);
        let reg: Vec<_> = ts
            .iter()
            .map(|&t| (t, dcm::region(c, t, phase, axis)))
            .collect();
        lower.push(reg.iter().map(|(t, r)| (*t, r.min)).collect());
        upper.push(reg.iter().map(|(t, r)| (*t, r.max)).collect());
    }
    let (wl, wh) = (c.omega.min, c.omega.max);
    let band = plan
        .times
        .iter()
        .zip(&plan.samples)
        .map(|(&t, e)| {
            let (x_lo, x_hi) = (e[axis] + e[3 + axis] / wh, e[axis] + e[3 + axis] / wl);
            (t, x_lo.min(x_hi), x_lo.max(x_hi))
        })
        .collect();
    p.band(labels::DCM_OMEGA, band, alpha(style::DCM, 0.25));
    p.step_line(labels::LOWER, lower, style::bound_line(style::LOWER));
    p.step_line(labels::UPPER, upper, style::bound_line(style::UPPER));
    let tt = c.phases.step_time;
    let d = plan.footholds.next[axis];
    p.line(
        labels::DESIRED_DCM,
        vec![(tt, d), (c.phases.end(), d)],
        Stroke::new(opaque(style::DESIRED), 2, super::figure::Dash::Dotted),
    );
    p.line(
        labels::DCM,
        series(plan, |t, e| plan.dcm(t, e)[axis]),
        style::main_line(style::DCM),
    );
    p
}

/// Fig. 9: the DCM in x and y with the capture regions.
pub fn dcm_figure(plan: &Plan) -> Figure {
    let mut f = Figure::new(
        "DCM profiles generated by LC-KMP inside the capture regions — cf. Fig. 9",
        1500,
        600,
    );
    f.subtitle(plan_subtitle(plan));
    f.row(1.0, (0..2).map(|a| dcm_panel(plan, a)).collect());
    f
}

/// The implied CoP along one horizontal axis (eq. 7 with the omega of eq. 8) against time,
/// with the extent of the support region of each phase (the sole in single support, the
/// hull of both soles in double support) and the CoM for reference.
pub fn cop_panel(plan: &Plan, axis: usize) -> Panel {
    let axis = axis.min(1);
    let a = AXES[axis];
    let mut p = Panel::new(
        format!("CoP {a} and support region"),
        "t (s)",
        format!("p_{a} (m)"),
    );
    // Phase names and boundaries without the shading, which would mix with the region.
    let unshaded: Vec<_> = plan_phases(plan)
        .into_iter()
        .map(|(n, a, b, _)| (n, a, b, false))
        .collect();
    p.phases(&unshaded);
    let c = plan.constraints();
    let mut lower = Vec::new();
    let mut upper = Vec::new();
    for phase in Phase::ALL {
        let s = c.phases.span(phase);
        let poly = &c.polygons[phase.index()];
        let lo = poly
            .vertices
            .iter()
            .map(|v| v[axis])
            .fold(f64::INFINITY, f64::min);
        let hi = poly
            .vertices
            .iter()
            .map(|v| v[axis])
            .fold(f64::NEG_INFINITY, f64::max);
        p.band(
            labels::SUPPORT,
            vec![(s.min, lo, hi), (s.max, lo, hi)],
            style::support_fill(),
        );
        lower.push(vec![(s.min, lo), (s.max, lo)]);
        upper.push(vec![(s.min, hi), (s.max, hi)]);
    }
    let edge = Stroke::new(opaque(style::SUPPORT), 1, super::figure::Dash::Solid);
    p.step_line("", lower, edge);
    p.step_line("", upper, edge);
    p.line(
        labels::COM,
        series(plan, |_, e| e[axis]),
        Stroke::new(alpha(style::COM, 0.7), 1, super::figure::Dash::Solid),
    );
    p.line(
        labels::COP,
        series(plan, |t, e| plan.cop(t, e)[axis]),
        style::main_line(style::COP),
    );
    p
}

/// Top view (x-y): the three footprints (labelled previous / current / next), the outlines
/// of the two double-support hulls, and the CoM, DCM and CoP paths with the desired CoM
/// positions.
pub fn top_view_panel(plan: &Plan) -> Panel {
    let mut p = Panel::new("Top view", "x (m)", "y (m)");
    let c = plan.constraints();
    let support = plan.footholds.support;
    let feet = [
        (
            &c.previous,
            style::FOOT_PREVIOUS,
            "previous dⁱ⁻¹",
            support.other(),
        ),
        (&c.current, style::FOOT_CURRENT, "current dⁱ", support),
        (&c.next, style::FOOT_NEXT, "next dⁱ⁺¹", support.other()),
    ];
    let mean_y = feet.iter().map(|f| f.0.center.y).sum::<f64>() / 3.0;
    for (foot, color, name, side) in feet {
        let (xr, yr) = (foot.x_range(), foot.y_range());
        // The sole turned by its heading (the same corners as the rectangle for yaw 0).
        p.polygon(
            "",
            foot.corners().iter().map(|v| (v.x, v.y)).collect(),
            Some(alpha(color, 0.16)),
            Some(Stroke::new(opaque(color), 2, super::figure::Dash::Solid)),
        );
        p.markers(
            "",
            vec![(foot.center.x, foot.center.y)],
            Marker::new(Shape::Cross, 4, opaque(color), false),
        );
        let text = if std::ptr::eq(foot, &c.current) {
            format!("{name} ({}, support)", side.name())
        } else {
            format!("{name} ({})", side.name())
        };
        let cx = 0.5 * (xr.min + xr.max);
        if foot.center.y >= mean_y {
            p.note(
                Coord::Data(cx),
                Coord::Data(yr.max + 0.01),
                text,
                HAlign::Center,
                VAlign::Bottom,
            );
            p.include_y(yr.max + 0.05);
        } else {
            p.note(
                Coord::Data(cx),
                Coord::Data(yr.min - 0.01),
                text,
                HAlign::Center,
                VAlign::Top,
            );
            p.include_y(yr.min - 0.05);
        }
    }
    let hull_stroke = Stroke::new(opaque(style::SUPPORT), 1, super::figure::Dash::Dashed);
    for ph in [Phase::Ds1, Phase::Ds2] {
        let v = c.polygons[ph.index()]
            .vertices
            .iter()
            .map(|v| (v.x, v.y))
            .collect();
        p.polygon(labels::HULL, v, None, Some(hull_stroke));
    }
    p.line(
        labels::COM,
        series_xy(plan, |_, e| [e[0], e[1]]),
        style::main_line(style::COM),
    );
    p.line(
        labels::DCM,
        series_xy(plan, |t, e| plan.dcm(t, e)),
        style::main_line(style::DCM),
    );
    p.line(
        labels::COP,
        series_xy(plan, |t, e| plan.cop(t, e)),
        style::main_line(style::COP),
    );
    p.markers(
        labels::DESIRED,
        plan.desired.iter().map(|d| (d.eta[0], d.eta[1])).collect(),
        style::desired_marker(),
    );
    p.x_pad = (0.03, 0.03);
    p.y_pad = (0.03, 0.03);
    p.ticks = (10, 8);
    p.equal_aspect();
    p
}

fn series_xy(
    plan: &Plan,
    f: impl Fn(f64, &crate::model::state::Eta) -> [f64; 2],
) -> Vec<(f64, f64)> {
    plan.times()
        .iter()
        .zip(&plan.samples)
        .map(|(&t, e)| {
            let [x, y] = f(t, e);
            (x, y)
        })
        .collect()
}

/// The CoP's margin inside the support polygon of its phase against time: the distance
/// from the implied CoP to the nearest edge line, positive inside (a negative value is a
/// CoP outside the support region).
pub fn cop_margin_panel(plan: &Plan) -> Panel {
    let mut p = Panel::new(
        "CoP margin inside the support polygon",
        "t (s)",
        "margin (m)",
    );
    let unshaded: Vec<_> = plan_phases(plan)
        .into_iter()
        .map(|(n, a, b, _)| (n, a, b, false))
        .collect();
    p.phases(&unshaded);
    p.hline(
        labels::SUPPORT_EDGE,
        0.0,
        Stroke::new(opaque(style::SUPPORT), 2, super::figure::Dash::Dashed),
    );
    p.line(
        labels::COP_MARGIN,
        series(plan, |t, e| {
            let [x, y] = plan.cop(t, e);
            -plan
                .constraints()
                .support_polygon(t)
                .max_violation(nalgebra::Vector2::new(x, y))
        }),
        style::main_line(style::COP),
    );
    p.include_y(0.0);
    p
}

/// The implied CoP in x and y against time with the support extents; the top view and the
/// CoP margin.
pub fn cop_figure(plan: &Plan) -> Figure {
    let mut f = Figure::new(
        "Implied CoP inside the support region, and the top view of feet, CoM, DCM and CoP",
        1500,
        1120,
    );
    f.subtitle(plan_subtitle(plan));
    f.row(1.0, (0..2).map(|a| cop_panel(plan, a)).collect());
    f.row_with_widths(
        1.3,
        vec![0.64, 0.36],
        vec![top_view_panel(plan), cop_margin_panel(plan)],
    );
    f
}

/// Everything on one page: CoM x, y, z (Fig. 8), DCM x, y (Fig. 9), CoP x, y and the top
/// view.
pub fn summary_figure(skill: &Skill, plan: &Plan) -> Figure {
    let mut f = Figure::new(
        "safegait plan summary: CoM (cf. Fig. 8), DCM (cf. Fig. 9), CoP and top view",
        1500,
        1440,
    );
    f.subtitle(plan_subtitle(plan));
    f.row(1.0, (0..3).map(|a| com_panel(skill, plan, a, 0)).collect());
    f.row(
        1.0,
        vec![dcm_panel(plan, 0), dcm_panel(plan, 1), cop_panel(plan, 0)],
    );
    f.row_with_widths(
        1.15,
        vec![2.0, 1.0],
        vec![top_view_panel(plan), cop_panel(plan, 1)],
    );
    f
}
