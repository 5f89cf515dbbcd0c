//! The files of `safegait push-sweep --out DIR`: every bisection run (`trials.csv`), the
//! thresholds (`thresholds.csv`) and a plot of the thresholds by direction
//! (`thresholds.svg`).
//!
//! A sweep is given as rows `(direction name, mode name, sweep)`.

use crate::apps::report::figure::{
    Coord, Dash, Figure, HAlign, Marker, Panel, Shape, Stroke, VAlign,
};
use crate::apps::report::style::{self, alpha, opaque};
use crate::error::Error;
use crate::sim::push::PushDirection;
use crate::util::table::{Cell, CsvText, f, s};
use crate::walk::sweep::DirectionSweep;

/// One sweep: direction name, mode name (`closed_loop` / `open_loop`), result.
pub type SweepRow<'a> = (String, String, &'a DirectionSweep);

/// `trials.csv`: every trial of every sweep in the order run: direction, mode, trial
/// number, impulse (N s) and as a velocity change (m/s), survived, fell, and the cycles
/// planned from a state that was not capturable.
pub fn trials_csv(rows: &[SweepRow], mass_kg: f64) -> String {
    let mut out = CsvText::new(&[
        ("direction", "-"),
        ("mode", "-"),
        ("trial", "-"),
        ("impulse_Ns", "N*s"),
        ("delta_v_mps", "m/s"),
        ("survived", "-"),
        ("fell", "-"),
        ("not_capturable", "-"),
    ]);
    for (d, m, r) in rows {
        for (k, t) in r.trials.iter().enumerate() {
            out.row((
                s(d.clone()),
                s(m.clone()),
                Cell::Int(k as i64),
                f(t.impulse_ns, 4),
                f(t.impulse_ns / mass_kg, 5),
                Cell::Bool(t.survived),
                Cell::Bool(t.fell),
                Cell::Int(t.not_capturable as i64),
            ));
        }
    }
    out.finish()
}

/// `thresholds.csv`: per direction and mode, the largest impulse survived and the smallest
/// that failed (empty when the largest tried was survived), in N s and m/s, and whether the
/// walk failed even without a push.
pub fn thresholds_csv(rows: &[SweepRow], mass_kg: f64) -> String {
    let mut out = CsvText::new(&[
        ("direction", "-"),
        ("mode", "-"),
        ("largest_survived_Ns", "N*s"),
        ("largest_survived_mps", "m/s"),
        ("smallest_failed_Ns", "N*s"),
        ("smallest_failed_mps", "m/s"),
        ("fails_without_push", "-"),
        ("trials", "-"),
    ]);
    for (d, m, r) in rows {
        let failed = |v: Option<f64>, scale: f64, n: usize| match v {
            Some(x) => f(x / scale, n),
            None => s(""),
        };
        out.row((
            s(d.clone()),
            s(m.clone()),
            f(r.largest_survived_ns, 4),
            f(r.largest_survived_ns / mass_kg, 5),
            failed(r.smallest_failed_ns, 1.0, 4),
            failed(r.smallest_failed_ns, mass_kg, 5),
            Cell::Bool(r.fails_without_push),
            Cell::Int(r.trials.len() as i64),
        ));
    }
    out.finish()
}

fn mode_color(mode: &str) -> plotters::style::RGBColor {
    if mode == "closed_loop" {
        style::COM
    } else {
        style::DESIRED
    }
}

/// `thresholds.svg`: left, the largest velocity change survived drawn in its direction
/// (top view, m/s), one outline per mode; right, the thresholds per direction as bars with
/// the bisection's last bracket.
pub fn thresholds_figure(
    rows: &[SweepRow],
    mass_kg: f64,
    scenario: &str,
    time_s: f64,
) -> Result<String, Error> {
    let mut polar = Panel::new(
        "Largest push survived, by direction (top view)",
        "Δv_x (m/s)",
        "Δv_y (m/s)",
    );
    let mut modes: Vec<&str> = Vec::new();
    for (_, m, _) in rows {
        if !modes.contains(&m.as_str()) {
            modes.push(m);
        }
    }
    for mode in &modes {
        let color = mode_color(mode);
        let mut pts = Vec::new();
        for (d, _, r) in rows.iter().filter(|(_, m, _)| m == mode) {
            let Some(dir) = PushDirection::from_name(d) else {
                continue;
            };
            let u = dir.unit();
            let v = r.largest_survived_ns / mass_kg;
            pts.push((u.x * v, u.y * v));
        }
        // Around the origin by angle, so that the outline does not cross itself.
        pts.sort_by(|a, b| a.1.atan2(a.0).total_cmp(&b.1.atan2(b.0)));
        let label = mode.replace('_', " ");
        if pts.len() >= 3 {
            polar.polygon(
                &label,
                pts.clone(),
                Some(alpha(color, 0.12)),
                Some(Stroke::new(opaque(color), 2, Dash::Solid)),
            );
        }
        polar.markers(
            &label,
            pts,
            Marker::new(Shape::Circle, 5, opaque(color), true),
        );
    }
    polar.markers(
        "",
        vec![(0.0, 0.0)],
        Marker::new(Shape::Cross, 5, opaque(style::TEXT), false),
    );
    polar.include_x(0.0).include_y(0.0);
    polar.x_pad = (0.15, 0.15);
    polar.y_pad = (0.15, 0.15);
    polar.equal_aspect();

    let mut bars = Panel::new(
        "Thresholds per direction (bars: largest survived; whiskers: smallest failed)",
        "direction (index, named above)",
        "impulse (N s)",
    );
    let mut dirs: Vec<&str> = Vec::new();
    for (d, _, _) in rows {
        if !dirs.contains(&d.as_str()) {
            dirs.push(d);
        }
    }
    let width = 0.8 / modes.len().max(1) as f64;
    for (i, d) in dirs.iter().enumerate() {
        for (j, mode) in modes.iter().enumerate() {
            let Some((_, _, r)) = rows.iter().find(|(x, m, _)| x == d && m == mode) else {
                continue;
            };
            let x0 = i as f64 - 0.4 + j as f64 * width;
            let color = mode_color(mode);
            bars.rect(
                &mode.replace('_', " "),
                (x0 + 0.05 * width, x0 + 0.95 * width),
                (0.0, r.largest_survived_ns),
                Some(alpha(color, 0.55)),
                Some(Stroke::new(opaque(color), 1, Dash::Solid)),
            );
            if let Some(hi) = r.smallest_failed_ns {
                let xc = x0 + 0.5 * width;
                bars.line(
                    "",
                    vec![(xc, r.largest_survived_ns), (xc, hi)],
                    Stroke::new(opaque(style::TEXT), 1, Dash::Solid),
                );
            }
        }
        bars.note(
            Coord::Data(i as f64),
            Coord::Frac(0.985),
            d.to_string(),
            HAlign::Center,
            VAlign::Top,
        );
    }
    bars.include_y(0.0);
    bars.include_x(-0.5).include_x(dirs.len() as f64 - 0.5);
    bars.y_pad = (0.0, 0.16);
    bars.ticks = (dirs.len().max(2), 6);

    let mut fig = Figure::new("Push sweep: the largest push the walk survives", 1500, 700);
    fig.subtitle(format!(
        "scenario {scenario} · push at t = {time_s:.3} s · mass {mass_kg} kg · survived = no fall and stopped on one foot"
    ));
    fig.row_with_widths(1.0, vec![0.45, 0.55], vec![polar, bars]);
    fig.render()
}
