//! `demos import` on a log written by `walk` (the simulation's own 1 kHz ticks, as
//! `trajectory.csv`): the cycles are cut where the contacts say, each is the log expressed
//! in its support foot's frame (checked against the scenario's footholds and the log's own
//! samples, not against the importer's numbers), and the imported set learns a skill whose
//! Task 1 and Task 2 plans meet every criterion, checked independently: desired points
//! within 3 mm (measured by evaluating the plan), rows on a grid the planner never checked
//! (tests/common), at rest at 2T, the CoP inside the support.

mod common;

use safegait::apps::walk_output::trajectory_csv;
use safegait::demos::DemoSet;
use safegait::demos::import::{ImportSettings, import, read_log};
use safegait::prelude::*;
use safegait::walk::{Mode, Overrides, Scenario, walk};

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("safegait-import-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("tmp dir");
    d
}

#[test]
fn a_walk_log_becomes_demonstrations_that_learn_a_skill_meeting_every_criterion() {
    let scenario = Scenario::resolve("walk-20", &Overrides::default()).expect("walk-20");
    let result = walk(&scenario, Mode::ClosedLoop, true).expect("walk");
    assert!(result.summary.stopped && !result.summary.fell);
    let dir = tmp("log");
    let log_path = dir.join("trajectory.csv");
    std::fs::write(&log_path, trajectory_csv(&result)).expect("write log");

    // Any time origin: the same log 100 s later gives the same demonstrations.
    let text = std::fs::read_to_string(&log_path).expect("read");
    let shifted: String = text
        .lines()
        .map(|l| match l.split_once(',') {
            Some((t, rest)) if t.parse::<f64>().is_ok() => {
                format!("{:.3},{rest}\n", t.parse::<f64>().unwrap() + 100.0)
            }
            _ => format!("{l}\n"),
        })
        .collect();
    let shifted_path = dir.join("shifted.csv");
    std::fs::write(&shifted_path, shifted).expect("write shifted");

    let robot = Robot::walker2();
    let settings = ImportSettings::new("walker2", robot.step_time_s, robot.double_support_ratio);
    let log = read_log(&log_path).expect("read log");
    let imported = import(&log, None, &settings, &mut |_, _| {}).expect("import");
    let again = import(
        &read_log(&shifted_path).expect("read"),
        None,
        &settings,
        &mut |_, _| {},
    )
    .expect("import shifted");
    assert_eq!(imported.kept.len(), again.kept.len());
    for (a, b) in imported.set.demos.iter().zip(&again.set.demos) {
        let d = a
            .eta
            .iter()
            .zip(&b.eta)
            .map(|(x, y)| (x - y).amax())
            .fold(0.0, f64::max);
        assert!(d < 1e-9, "{}: shifted log differs by {d}", a.name);
    }

    // 21 touchdowns: every double support with a known middle and two more after it is a
    // cycle (the first is cut by the log's start, the last two have no two steps after).
    let steps = result.summary.steps;
    assert_eq!(
        imported.kept.len(),
        steps - 2,
        "skipped: {:?}",
        imported.skipped
    );
    let tt = robot.step_time_s;
    for (k, demo) in imported.kept.iter().zip(&imported.set.demos) {
        assert_eq!(demo.t[0], 0.0);
        assert!((demo.t[demo.t.len() - 1] - 2.0 * tt).abs() < 1e-12);
        // Independent frame: the support foothold of the cycle is foothold `cycle + 1`
        // of the scenario (footholds 0 and 1 are the start stance).
        let support = &scenario.footholds[k.cycle + 1];
        assert_eq!(support.side, k.support);
        // The log's own sample at the cycle's start (a 1 ms tick: the middle of a double
        // support of the simulation lies on the grid or half-way between two ticks).
        let i = result
            .samples
            .iter()
            .position(|s| s.t >= k.start_s - 1e-9)
            .expect("sample");
        let (a, b) = (&result.samples[i.saturating_sub(1)], &result.samples[i]);
        let w = if (b.t - a.t).abs() < 1e-12 {
            1.0
        } else {
            (k.start_s - a.t) / (b.t - a.t)
        };
        let c: Vec<f64> = (0..3)
            .map(|j| a.eta[j] + w.clamp(0.0, 1.0) * (b.eta[j] - a.eta[j]))
            .collect();
        let sign = if k.support == Side::Left { -1.0 } else { 1.0 };
        let expect = [
            c[0] - support.position[0],
            sign * (c[1] - support.position[1]),
            c[2] - support.position[2],
        ];
        for j in 0..3 {
            assert!(
                (demo.eta[0][j] - expect[j]).abs() < 1e-5,
                "{} axis {j}: {} vs {}",
                demo.name,
                demo.eta[0][j],
                expect[j]
            );
        }
        // Right support in the canonical frame: the previous (left) foot is at +y.
        assert!(
            demo.eta[0][1] > 0.0,
            "{}: starts between the feet",
            demo.name
        );
    }

    // Through the files, as `demos import --out` writes them.
    let set_dir = dir.join("set");
    imported.set.write_dir(&set_dir).expect("write set");
    let set = DemoSet::load_dir(&set_dir).expect("load set");
    assert_eq!(set.len(), imported.kept.len());

    let skill = Skill::builder(robot.clone())
        .demos(set)
        .learn()
        .expect("learn");
    for task in [Task::Task1, Task::Task2] {
        let footholds = task.footholds(&robot);
        let plan = skill
            .planner()
            .plan(&PlanRequest::new(footholds))
            .expect("plan");
        for d in &plan.desired {
            let e = plan.eval(d.t);
            let err = (0..3).map(|j| (e[j] - d.eta[j]).abs()).fold(0.0, f64::max);
            assert!(
                err < 3e-3,
                "{task:?}: desired point at t = {} missed by {err}",
                d.t
            );
        }
        // The last desired point is at rest over the next foothold, at the nominal height.
        let end = plan.eval(plan.duration());
        assert!((end[0] - footholds.next.x).abs() < 3e-3);
        assert!((end[1] - footholds.next.y).abs() < 3e-3);
        assert!((end[2] - footholds.next.z - robot.nominal_com_height_m).abs() < 3e-3);
        assert!(common::speed_at_end(&plan) < 1e-3, "{task:?}: not at rest");
        let (worst, at) = common::worst_between_grid(&plan, &robot);
        assert!(worst <= 1e-4, "{task:?}: violation {worst} at t = {at}");
    }
}
