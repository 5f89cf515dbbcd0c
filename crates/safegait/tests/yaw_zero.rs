//! The paper's tasks with every yaw 0 give the same plans as before headings existed
//! (issue 16): the CoM, velocity and acceleration on the 1 ms grid of Task 1 and Task 2
//! (Walker2 and COMAN, right and left support, both formulations, and a request from a
//! pushed state) against `tests/data/yaw0_plans.txt`, written with `SAFEGAIT_BLESS=1` by
//! the code before footholds had a heading (with the exact start of a plan from a given
//! state, which changed the pushed cases). The file holds the bits of every value, so the
//! comparison is against that code's numbers, not this one's.

use std::fmt::Write as _;
use std::sync::Arc;

use safegait::learn::Formulation;
use safegait::prelude::*;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/yaw0_plans.txt");

fn cases() -> Vec<(String, Arc<Skill>, PlanRequest)> {
    let mut out = Vec::new();
    for (rname, robot) in [
        ("walker2", Robot::walker2()),
        ("coman", Robot::resolve("coman").expect("coman")),
    ] {
        for (fname, formulation) in [
            ("safegait", Formulation::safegait()),
            ("paper", Formulation::paper()),
        ] {
            let skill = Skill::builder(robot.clone())
                .formulation(formulation)
                .learn()
                .expect("learn");
            for task in [Task::Task1, Task::Task2] {
                let f = task.footholds(&robot);
                out.push((
                    format!("{rname}/{fname}/{}/right", task.name()),
                    skill.clone(),
                    PlanRequest::new(f),
                ));
                out.push((
                    format!("{rname}/{fname}/{}/left", task.name()),
                    skill.clone(),
                    PlanRequest::new(f.mirrored()),
                ));
            }
            // A request from a state off the nominal one (a push sideways).
            let f = Task::Task2.footholds(&robot);
            let mut state = Eta::zeros();
            state[0] = 0.5 * (f.previous.x + f.current.x) + 0.01;
            state[1] = 0.5 * (f.previous.y + f.current.y) - 0.01;
            state[2] = 0.5 * (f.previous.z + f.current.z) + robot.nominal_com_height_m;
            state[3] = 0.3;
            state[4] = -0.1;
            let mut req = PlanRequest::new(f);
            req.initial_state = Some(state);
            out.push((format!("{rname}/{fname}/task2/pushed"), skill.clone(), req));
        }
    }
    out
}

fn render() -> String {
    let mut s = String::new();
    for (name, skill, req) in cases() {
        let plan = match skill.plan(&req) {
            Ok(p) => p,
            Err(PlanError::NotCapturable { plan, .. }) | Err(PlanError::Unsafe { plan, .. }) => {
                *plan
            }
            Err(e) => {
                writeln!(s, "{name} error").unwrap();
                let _ = e;
                continue;
            }
        };
        writeln!(s, "{name} {}", plan.times().len()).unwrap();
        for &t in plan.times() {
            let e = plan.eval(t);
            let bits: Vec<String> = e.iter().map(|v| format!("{:016x}", v.to_bits())).collect();
            writeln!(s, "{}", bits.join(" ")).unwrap();
        }
    }
    s
}

#[test]
fn paper_tasks_with_yaw_zero_plan_as_before() {
    let now = render();
    if std::env::var_os("SAFEGAIT_BLESS").is_some() {
        std::fs::write(FILE, &now).expect("write");
        return;
    }
    let stored = std::fs::read_to_string(FILE).expect("read the stored plans");
    let (mut lines_a, mut lines_b) = (stored.lines(), now.lines());
    let mut worst = (0.0f64, String::new());
    let mut current = String::new();
    let mut plans = 0;
    loop {
        match (lines_a.next(), lines_b.next()) {
            (None, None) => break,
            (Some(a), Some(b)) => {
                if a.contains('/') || b.contains('/') {
                    assert_eq!(
                        a, b,
                        "the same plans, in the same order, with as many times"
                    );
                    current = a.to_string();
                    plans += 1;
                    continue;
                }
                for (x, y) in a.split(' ').zip(b.split(' ')) {
                    let x = f64::from_bits(u64::from_str_radix(x, 16).unwrap());
                    let y = f64::from_bits(u64::from_str_radix(y, 16).unwrap());
                    let d = (x - y).abs();
                    if d > worst.0 {
                        worst = (d, current.clone());
                    }
                }
            }
            _ => panic!("a different number of lines"),
        }
    }
    eprintln!(
        "{plans} plans, max difference {:.3e} ({})",
        worst.0, worst.1
    );
    assert!(plans >= 20);
    assert!(
        worst.0 <= 1e-12,
        "max difference {} in {}",
        worst.0,
        worst.1
    );
}
