//! Tests of the plan plots: well-formed SVG with the expected content, byte-identical
//! re-renders, robustness to non-finite samples, and the frame mapping of the reference.

use super::figure::Item;
use super::plan_plots;
use super::plots::{self, labels};
use crate::learn::skill::Skill;
use crate::model::Task;
use crate::plan::{Plan, PlanRequest};

fn skill() -> std::sync::Arc<Skill> {
    crate::learn::skill::test_skill()
}

fn plan(skill: &Skill, mirrored: bool) -> Plan {
    let mut f = Task::Task2.footholds(skill.robot());
    if mirrored {
        f = f.mirrored();
    }
    skill.plan(&PlanRequest::new(f)).expect("plan")
}

/// A minimal XML well-formedness check: balanced tags, quoted attributes, no stray `<`
/// or unescaped `&` in text.
fn check_xml(svg: &str) -> Result<(), String> {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = svg;
    while let Some(open) = rest.find('<') {
        let text = &rest[..open];
        check_text(text)?;
        let after = &rest[open + 1..];
        let close = after.find('>').ok_or("unterminated tag")?;
        let tag = &after[..close];
        rest = &after[close + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            match stack.pop() {
                Some(top) if top == name.trim() => {}
                other => return Err(format!("closing </{name}> but open {other:?}")),
            }
            continue;
        }
        if !tag.matches('"').count().is_multiple_of(2) {
            return Err(format!("unbalanced quotes in <{tag}>"));
        }
        let self_closing = tag.ends_with('/');
        let name: String = tag
            .trim_end_matches('/')
            .split_whitespace()
            .next()
            .ok_or("empty tag")?
            .to_string();
        if !self_closing {
            stack.push(name);
        }
    }
    check_text(rest)?;
    if stack.is_empty() {
        Ok(())
    } else {
        Err(format!("unclosed tags {stack:?}"))
    }
}

fn check_text(text: &str) -> Result<(), String> {
    for (i, _) in text.match_indices('&') {
        let ent = &text[i..];
        let ok = ["&lt;", "&gt;", "&amp;", "&quot;", "&apos;"]
            .iter()
            .any(|e| ent.starts_with(e));
        if !ok {
            return Err(format!("unescaped & in {:?}", &ent[..ent.len().min(20)]));
        }
    }
    Ok(())
}

/// How often `label` is written as a text element.
fn text_count(svg: &str, label: &str) -> usize {
    svg.matches(&format!(">\n{label}\n</text>")).count()
}

#[test]
fn plots_are_well_formed_svg_with_expected_content() {
    let skill = skill();
    let plan = plan(&skill, false);
    let out = plan_plots(&skill, &plan).expect("plots");
    let names: Vec<&str> = out.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["demos.svg", "com.svg", "dcm.svg", "cop.svg", "summary.svg"]
    );
    let expect: [(&str, &[&str]); 5] = [
        (
            "demos.svg",
            &[
                "cf. Fig. 7",
                "canonical frame",
                labels::DEMOS,
                labels::GMM,
                "c_z (m)",
            ],
        ),
        (
            "com.svg",
            &[
                "cf. Fig. 8",
                labels::COM,
                labels::REFERENCE,
                labels::REFERENCE_BAND,
                labels::DESIRED,
                "ċ_z (m/s)",
                "t (s)",
            ],
        ),
        (
            "dcm.svg",
            &[
                "cf. Fig. 9",
                labels::DCM,
                labels::LOWER,
                labels::UPPER,
                labels::DESIRED_DCM,
                "ξ_y (m)",
                "2nd SS",
            ],
        ),
        (
            "cop.svg",
            &[
                "Top view",
                labels::COP,
                labels::SUPPORT,
                labels::HULL,
                "previous dⁱ⁻¹ (left)",
                "current dⁱ (right, support)",
                "next dⁱ⁺¹ (left)",
                "x (m)",
            ],
        ),
        (
            "summary.svg",
            &["summary", labels::COM, labels::DCM, labels::COP],
        ),
    ];
    for ((name, svg), (ename, want)) in out.iter().zip(expect) {
        assert_eq!(name, ename);
        assert!(svg.starts_with("<svg"), "{name} does not start with <svg");
        assert!(
            svg.trim_end().ends_with("</svg>"),
            "{name} does not end with </svg>"
        );
        check_xml(svg).unwrap_or_else(|e| panic!("{name}: {e}"));
        for w in want {
            assert!(svg.contains(w), "{name} lacks {w:?}");
        }
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "{name} has non-finite numbers"
        );
    }
    // The legend lists a series once although six panels draw it.
    let com = &out[1].1;
    assert_eq!(text_count(com, labels::COM), 1);
    assert_eq!(text_count(com, labels::DESIRED), 1);
}

#[test]
fn plots_are_deterministic() {
    let skill = skill();
    let plan = plan(&skill, false);
    let a = plan_plots(&skill, &plan).expect("plots");
    let b = plan_plots(&skill, &plan).expect("plots");
    assert!(a == b, "two renders of the same plan differ");
    // A skill learned again and planned again draws the same bytes.
    let skill2 = self::skill();
    let plan2 = self::plan(&skill2, false);
    let c = plan_plots(&skill2, &plan2).expect("plots");
    for ((n, x), (_, y)) in a.iter().zip(&c) {
        assert!(x == y, "{n} differs between two learned skills");
    }
}

#[test]
fn non_finite_samples_are_skipped() {
    let mut skill = skill();
    let mut plan = plan(&skill, false);
    let skill = std::sync::Arc::get_mut(&mut skill).expect("the only handle on the skill");
    // NaN and infinity in a few samples, a whole state, demos and a GMM component.
    let n = plan.samples.len();
    plan.samples[10][0] = f64::NAN;
    plan.samples[n / 2][4] = f64::INFINITY;
    plan.samples[n / 3] = crate::model::state::Eta::repeat(f64::NAN);
    plan.desired[1].eta[2] = f64::NAN;
    skill.demos.demos[0].eta[3][1] = f64::NAN;
    skill.gmm.covariances[0][(0, 0)] = f64::NAN;
    skill.reference.cov[5][(1, 1)] = -1.0;
    let out = plan_plots(skill, &plan).expect("plots with NaN samples");
    for (name, svg) in &out {
        check_xml(svg).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "{name} draws a non-finite value"
        );
    }
    // The broken GMM component is left out, the others are drawn.
    let active = skill.gmm.priors.iter().filter(|&&p| p > 0.0).count();
    let ellipses = plots::demos_panel(skill, 0)
        .items
        .iter()
        .filter(|i| matches!(i, Item::Polygon { label, .. } if label == labels::GMM))
        .count();
    assert_eq!(ellipses, active - 1);

    // Nothing finite at all still renders (axes from the bounds, or [0, 1]).
    plan.samples
        .iter_mut()
        .for_each(|e| *e = crate::model::state::Eta::repeat(f64::NAN));
    let out = plan_plots(skill, &plan).expect("plots of an all-NaN plan");
    assert!(
        out.iter()
            .all(|(_, s)| s.starts_with("<svg") && !s.contains("NaN"))
    );
}

#[test]
fn reference_is_mapped_to_the_world_frame() {
    let skill = skill();
    let right = plan(&skill, false);
    let left = plan(&skill, true);
    let reference_line = |p: &Plan, axis: usize| -> Vec<(f64, f64)> {
        plots::com_panel(&skill, p, axis, 0)
            .items
            .into_iter()
            .find_map(|i| match i {
                Item::Line { label, points, .. } if label == labels::REFERENCE => Some(points),
                _ => None,
            })
            .unwrap_or_default()
    };
    // Task 2 mirrored in y: the world reference y is mirrored, x is unchanged, and the
    // right-support reference starts near the midpoint of d^{i-1} and d^i in y.
    let (ry, ly) = (reference_line(&right, 1), reference_line(&left, 1));
    assert_eq!(ry.len(), skill.reference().len());
    for (a, b) in ry.iter().zip(&ly) {
        assert!((a.1 + b.1).abs() < 1e-12, "{a:?} vs {b:?}");
    }
    let (rx, lx) = (reference_line(&right, 0), reference_line(&left, 0));
    for (a, b) in rx.iter().zip(&lx) {
        assert!((a.1 - b.1).abs() < 1e-12);
    }
    let f = &right.footholds;
    let mid = 0.5 * (f.previous.y + f.current.y);
    assert!(
        (ry[0].1 - mid).abs() < 0.03,
        "reference y(0) = {} vs {mid}",
        ry[0].1
    );
}

#[test]
fn dcm_bounds_jump_at_phase_boundaries_and_match_the_plan() {
    let skill = skill();
    let plan = plan(&skill, false);
    let panel = plots::dcm_panel(&plan, 0);
    let lower = panel
        .items
        .iter()
        .find_map(|i| match i {
            Item::Line { label, points, .. } if label == labels::LOWER => Some(points.clone()),
            _ => None,
        })
        .unwrap_or_default();
    assert!(!lower.is_empty());
    // Every drawn bound point inside a phase equals plan.dcm_bounds(t).
    let spans: Vec<_> = crate::constraints::Phase::ALL
        .iter()
        .map(|&p| plan.constraints().phases.span(p))
        .collect();
    let on_boundary = |t: f64| {
        spans
            .iter()
            .any(|s| (t - s.min).abs() < 1e-12 || (t - s.max).abs() < 1e-12)
    };
    for &(t, v) in &lower {
        if !on_boundary(t) {
            assert!((v - plan.dcm_bounds(t)[0].min).abs() < 1e-12, "t = {t}");
        }
    }
    // The jump into the 1st SS is vertical: two points at its start time.
    let t_ss = spans[1].min;
    assert!(lower.iter().filter(|p| (p.0 - t_ss).abs() < 1e-12).count() >= 2);
}
