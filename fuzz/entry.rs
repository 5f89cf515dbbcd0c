// The checks each fuzz target runs on one input; included by the targets in fuzz_targets/
// and by the stable replay test crates/safegait/tests/fuzz_corpus.rs, so both exercise the
// same parser entry points. Every function must return normally for every input: an
// `Err` is fine, a panic (or a violated invariant below) is a bug.

#[allow(unused_imports)]
use std::path::Path;

/// Robot TOML: parse and validate; an accepted robot passes `validate` and survives a
/// round trip through its own TOML.
#[allow(dead_code)]
pub fn robot_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match safegait::Robot::from_toml_str(text, Some(Path::new("fuzz.toml"))) {
        Ok(robot) => {
            assert!(robot.validate().is_ok());
            let again = safegait::Robot::from_toml_str(&robot.to_toml_string(), None)
                .expect("an accepted robot must round-trip");
            assert_eq!(again, robot);
        }
        Err(e) => {
            assert!(!e.message.is_empty());
            let _ = e.to_string();
        }
    }
}

/// Footholds TOML: parse; accepted footholds are finite, round-trip, and the reach check
/// (typed infeasibility) runs on them without panicking.
#[allow(dead_code)]
pub fn footholds_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match safegait::Footholds::from_toml_str(text, Some(Path::new("fuzz.toml"))) {
        Ok(f) => {
            for v in [f.previous, f.current, f.next] {
                assert!(v.iter().all(|x| x.is_finite()));
            }
            let again = safegait::Footholds::from_toml_str(&f.to_toml_string(), None)
                .expect("accepted footholds must round-trip");
            assert_eq!(again, f);
            let robot = safegait::Robot::walker2();
            if let Err(i) = safegait::constraints::diagnose::check_reach(&robot, &f) {
                let _ = i.to_string();
            }
            let _ = f.check_reachable(&robot);
        }
        Err(e) => {
            assert!(!e.message.is_empty());
        }
    }
}

/// Demonstration CSV: parse; an accepted demonstration has finite, strictly increasing
/// times, finite states (also the estimated derivatives), a line per sample, and at least
/// the minimal number of samples.
#[allow(dead_code)]
pub fn demo_csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match safegait::demos::parse_demo_csv(text, "fuzz") {
        Ok(p) => {
            let d = &p.demo;
            assert!(d.t.len() >= safegait::demos::MIN_SAMPLES);
            assert_eq!(d.t.len(), d.eta.len());
            assert_eq!(d.t.len(), p.lines.len());
            assert!(d.t.iter().all(|t| t.is_finite()));
            assert!(d.t.windows(2).all(|w| w[0] < w[1]));
            assert!(d.eta.iter().all(|e| e.iter().all(|v| v.is_finite())));
        }
        Err(e) => {
            assert!(!e.message.is_empty());
            if let Some(l) = e.line {
                assert!(l >= 1 && l <= text.lines().count().max(1));
            }
        }
    }
}

/// Manifest TOML: parse a manifest whose listed files all read as the shipped
/// demonstration (so the set-level checks run); an accepted set has at least 2
/// demonstrations and a positive finite step time.
#[allow(dead_code)]
pub fn manifest_toml(data: &[u8]) {
    const DEMO: &str = include_str!("../data/walker2/demo_1.csv");
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let dir = Path::new("fuzz");
    let r = safegait::demos::DemoSet::from_manifest_text_with_source(
        text,
        &dir.join("manifest.toml"),
        |name| Ok((dir.join(name), DEMO.to_string())),
        safegait::Robot::resolve_builtin,
    );
    match r {
        Ok((set, source)) => {
            assert!(set.demos.len() >= 2);
            assert!(set.step_time_s.is_finite() && set.step_time_s > 0.0);
            assert!(set.check_step_time(&source).is_ok());
        }
        Err(e) => {
            assert!(!e.message.is_empty());
        }
    }
}
