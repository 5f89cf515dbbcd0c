//! Learning the default skill for profiling; prints the median times.
//!
//! `learn_profile N`. Instruction counts of learning alone (the demonstrations' loading
//! excluded): `valgrind --tool=callgrind --toggle-collect='*learn_all*'
//! target/release/examples/learn_profile 3`.
use safegait::apps::bench::Summary;
use safegait::demos::DemoSet;
use safegait::learn::skill::{Formulation, LearnConfig, Skill};
use safegait::model::robot::Robot;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let robot = Robot::walker2();
    let demos = safegait::demos::default_walker2_set()?;
    learn_all(&robot, &demos, n)
}

/// The measured part: `n` learns of the default skill.
#[inline(never)]
fn learn_all(robot: &Robot, demos: &DemoSet, n: usize) -> Result<(), Box<dyn std::error::Error>> {
    let (mut total, mut gmm) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let skill = Skill::learn(
            robot,
            demos,
            robot,
            &LearnConfig::default(),
            &Formulation::safegait(),
        )?;
        total.push(skill.learn_ms());
        gmm.push(skill.gmm_gmr_ms());
    }
    println!(
        "learn median {:.1} ms, of which GMM + GMR {:.1} ms",
        Summary::of(&total).median,
        Summary::of(&gmm).median
    );
    Ok(())
}
