//! Recursive feasibility of the receding horizon (issue 20, item 2; docs/method.md
//! section 13): the state a verified plan reaches at `T` is a start the next plan accepts, so
//! an unpushed walk inside the limits never replans from a state that is not capturable and
//! the reference never jumps at a replan.
//!
//! 300 seeded random Walker2 walks: straight steps forward, backward and of any width inside
//! the limits, stepping stones, per-step changes of step time and double-support ratio,
//! crouching and stretching, brakes, both start sides. Every walk is run in closed loop, every
//! third also in open loop. Each is checked here, from the plans themselves: every replan was
//! planned from its state as requested (no closest safe plan instead), and each plan starts
//! within 1 mm of the state it was asked to start from (computed here from the plan's
//! trajectory and the requested state). `SAFEGAIT_DUMP_DIR=DIR` writes the scenarios as files,
//! so that another build can walk the same ones (`safegait walk DIR/walk-000.toml --json`).

use std::path::Path;

use safegait::plan::Outcome;
use safegait::util::rng::Rng;
use safegait::walk::{GeneratorSet, Mode, Overrides, Scenario, walk_with};

/// The step timings the random walks choose from (s, `T_d / T`).
const TIMES: [f64; 3] = [0.6, 0.7, 0.8];
const RATIOS: [f64; 3] = [0.15, 0.2, 0.25];
const WALKS: usize = 300;

fn parse(text: &str) -> Option<Scenario> {
    Scenario::from_toml_str(text, Path::new("random.toml"), None, &Overrides::default()).ok()
}

/// `[[steps]]` timing keys: the walk's default (none) or one of the palette.
fn timing(rng: &mut Rng) -> String {
    if rng.uniform() < 0.5 {
        return String::new();
    }
    let t = TIMES[(rng.uniform() * 3.0) as usize % 3];
    let r = RATIOS[(rng.uniform() * 3.0) as usize % 3];
    format!("step_time_s = {t}\ndouble_support_ratio = {r}\n")
}

/// A random scenario text inside the limits (the validation may still refuse a step out of
/// reach; such a walk is drawn again).
fn random_walk(rng: &mut Rng) -> String {
    let side = if rng.uniform() < 0.5 { "right" } else { "left" };
    let width = rng.uniform_in(0.19, 0.29);
    let mut s =
        format!("robot = \"walker2\"\n[start]\nsupport = \"{side}\"\nwidth_m = {width:.4}\n");
    let segments = 2 + (rng.uniform() * 3.0) as usize;
    for _ in 0..segments {
        let w = rng.uniform_in(0.19, 0.29);
        if rng.uniform() < 0.65 {
            let count = 1 + (rng.uniform() * 2.0) as usize;
            let length = rng.uniform_in(-0.1, 0.25);
            s.push_str(&format!(
                "[[steps]]\nkind = \"straight\"\ncount = {count}\nlength_m = {length:.4}\nwidth_m = {w:.4}\n"
            ));
        } else {
            let n = 1 + (rng.uniform() * 2.0) as usize;
            let heights: Vec<String> = (0..n)
                .map(|_| format!("{:.4}", rng.uniform_in(-0.03, 0.03)))
                .collect();
            let length = rng.uniform_in(0.0, 0.2);
            s.push_str(&format!(
                "[[steps]]\nkind = \"stones\"\nlength_m = {length:.4}\nwidth_m = {w:.4}\nheights_m = [{}]\n",
                heights.join(", ")
            ));
        }
        s.push_str(&timing(rng));
    }
    s
}

/// A random walk with, sometimes, a crouch or stretch and a brake; `None` if refused.
fn random_scenario(rng: &mut Rng) -> Option<(String, Scenario)> {
    let mut text = random_walk(rng);
    let sc = parse(&text)?;
    let n = sc.footholds.len();
    if rng.uniform() < 0.35 && n > 3 {
        let from = 2 + (rng.uniform() * (n - 3) as f64) as usize;
        let dz = rng.uniform_in(-0.03, 0.03);
        text.push_str(&format!("[[height]]\nfrom_step = {from}\ndz_m = {dz:.4}\n"));
    }
    let sc = parse(&text)?;
    let starts = sc.cycle_starts();
    if rng.uniform() < 0.3 && starts.len() > 1 {
        let last = starts[starts.len() - 1];
        let t = rng.uniform_in(0.05, last - 1e-3);
        text.push_str(&format!("[brake]\ntime_s = {t:.3}\n"));
    }
    parse(&text).map(|sc| (text, sc))
}

#[test]
fn unpushed_random_walks_replan_from_capturable_states_and_join() {
    // One skill per timing of the palette, learned once for all walks.
    let mut palette = String::from("robot = \"walker2\"\n");
    for t in TIMES {
        for r in RATIOS {
            palette.push_str(&format!(
                "[[steps]]\nkind = \"straight\"\ncount = 1\nstep_time_s = {t}\ndouble_support_ratio = {r}\n"
            ));
        }
    }
    let palette = parse(&palette).expect("palette scenario");
    let skills = GeneratorSet::lc_kmp(&palette).expect("learn");
    let dump = std::env::var_os("SAFEGAIT_DUMP_DIR");

    let mut rng = Rng::new(20);
    let (mut walks, mut drawn, mut replans) = (0usize, 0usize, 0usize);
    let mut worst_join = 0.0f64;
    let mut failures = Vec::new();
    while walks < WALKS {
        drawn += 1;
        assert!(drawn < 20 * WALKS, "too many random walks refused");
        let Some((text, sc)) = random_scenario(&mut rng) else {
            continue;
        };
        if let Some(dir) = &dump {
            let p = Path::new(dir).join(format!("walk-{walks:03}.toml"));
            std::fs::write(&p, &text).expect("dump");
        }
        let modes: &[Mode] = if walks % 3 == 0 {
            &[Mode::ClosedLoop, Mode::OpenLoop]
        } else {
            &[Mode::ClosedLoop]
        };
        for &mode in modes {
            let r = walk_with(&sc, &skills, mode, false).expect("walk");
            if r.summary.fell || !r.summary.stopped {
                failures.push(format!(
                    "walk {walks} ({mode:?}) fell or did not stop:\n{text}"
                ));
            }
            for p in &r.plans {
                let Some(s) = p.requested_state else {
                    continue;
                };
                replans += 1;
                if !matches!(p.outcome, Outcome::Planned) {
                    failures.push(format!(
                        "walk {walks} ({mode:?}) cycle {} not capturable:\n{text}",
                        p.cycle
                    ));
                }
                let e0 = p.eval(0.0);
                let gap = (0..3).map(|i| (e0[i] - s[i]).abs()).fold(0.0, f64::max);
                worst_join = worst_join.max(gap);
                if gap > 1e-3 {
                    failures.push(format!(
                        "walk {walks} ({mode:?}) cycle {} starts {gap:.2e} m from its state:\n{text}",
                        p.cycle
                    ));
                }
            }
        }
        walks += 1;
    }
    println!(
        "{walks} walks ({drawn} drawn), {replans} replans, worst join {worst_join:.2e} m, {} failures",
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} failures, the first: {}",
        failures.len(),
        failures[0]
    );
}
