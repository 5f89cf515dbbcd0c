//! The C API through its entry points: skills from arrays equal skills from files, errors
//! say where (file, line, field; step, phase, time, family), NULLs are refused, and a skill
//! is shared by reference counting (freed before its planners, used by two threads).

#![allow(unsafe_code)]

use std::ffi::{CStr, CString, c_char};
use std::path::Path;
use std::ptr;

use safegait::demos::read_demo_csv;
use safegait_c::*;

fn demos_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../safegait/data/walker2")
}

fn text(p: *const c_char) -> Option<String> {
    // SAFETY: the library's strings are NUL-terminated and valid until the next call.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// The thread's last error.
fn last_error() -> sg_error_info {
    // SAFETY: `info` is writable.
    unsafe {
        let mut info = std::mem::zeroed::<sg_error_info>();
        assert_eq!(sg_last_error(&mut info), sg_status::SG_OK);
        info
    }
}

fn robot() -> *mut sg_robot {
    let mut robot = ptr::null_mut();
    // SAFETY: valid string and out-pointer.
    assert_eq!(
        unsafe { sg_robot_load(c"walker2".as_ptr(), &mut robot) },
        sg_status::SG_OK
    );
    robot
}

/// The default skill of `robot` (learned through the C API), a planner of it and an empty
/// plan handle.
fn learned(robot: *const sg_robot) -> (*mut sg_skill, *mut sg_planner, *mut sg_plan) {
    // SAFETY: valid handles and out-pointers.
    unsafe {
        let mut skill = ptr::null_mut();
        assert_eq!(
            sg_skill_learn(robot, ptr::null(), ptr::null(), 0, &mut skill),
            sg_status::SG_OK
        );
        let mut planner = ptr::null_mut();
        assert_eq!(sg_planner_new(skill, &mut planner), sg_status::SG_OK);
        let mut plan = ptr::null_mut();
        assert_eq!(sg_plan_new(&mut plan), sg_status::SG_OK);
        (skill, planner, plan)
    }
}

/// Plan Task 2 with a planner of `skill` and return the report and the plan's samples.
fn plan_task2(robot: *const sg_robot, skill: *const sg_skill) -> (sg_report, Vec<f64>) {
    // SAFETY: valid handles and out-pointers throughout.
    unsafe {
        let mut planner = ptr::null_mut();
        assert_eq!(sg_planner_new(skill, &mut planner), sg_status::SG_OK);
        let mut plan = ptr::null_mut();
        assert_eq!(sg_plan_new(&mut plan), sg_status::SG_OK);
        let mut f = std::mem::zeroed::<sg_footholds>();
        assert_eq!(sg_task_footholds(robot, 2, &mut f), sg_status::SG_OK);
        assert_eq!(sg_plan(planner, &f, ptr::null(), plan), sg_status::SG_OK);
        let mut r = sg_report::default();
        assert_eq!(sg_plan_report(plan, &mut r), sg_status::SG_OK);
        let (mut samples, mut count) = (ptr::null(), 0);
        assert_eq!(
            sg_plan_samples(plan, &mut samples, &mut count),
            sg_status::SG_OK
        );
        let v = std::slice::from_raw_parts(samples, 9 * count).to_vec();
        sg_plan_free(plan);
        sg_planner_free(planner);
        (r, v)
    }
}

/// Footholds with a heading through `sg_plan` give the plan the Rust API gives for the same
/// footholds, value for value; headings 0 are the axis-aligned plan.
#[test]
fn footholds_with_a_heading_plan_as_in_rust() {
    use safegait::prelude::*;
    let rust_robot = Robot::walker2();
    let skill_rs = Skill::builder(rust_robot.clone()).learn().expect("learn");
    let f_rs = Task::Task2
        .footholds(&rust_robot)
        .rotated(0.5, nalgebra::Vector3::zeros());
    assert!(f_rs.yaw.iter().all(|y| (*y - 0.5).abs() < 1e-15));
    let want = skill_rs
        .planner()
        .plan(&PlanRequest::new(f_rs))
        .expect("plan");
    let r = robot();
    // SAFETY: valid handles and out-pointers throughout.
    unsafe {
        let (skill, planner, plan) = learned(r);
        let v = |p: nalgebra::Vector3<f64>| [p.x, p.y, p.z];
        let f = sg_footholds {
            previous: v(f_rs.previous),
            current: v(f_rs.current),
            next: v(f_rs.next),
            support: sg_side::SG_SIDE_RIGHT as i32,
            yaw: f_rs.yaw,
        };
        assert_eq!(sg_plan(planner, &f, ptr::null(), plan), sg_status::SG_OK);
        let (mut samples, mut count) = (ptr::null(), 0);
        assert_eq!(
            sg_plan_samples(plan, &mut samples, &mut count),
            sg_status::SG_OK
        );
        let got = std::slice::from_raw_parts(samples, 9 * count);
        assert_eq!(count, want.samples.len());
        for (k, e) in want.samples.iter().enumerate() {
            for i in 0..9 {
                assert_eq!(got[9 * k + i], e[i], "sample {k}, component {i}");
            }
        }
        // The paper's tasks come back axis-aligned.
        let mut back = std::mem::zeroed::<sg_footholds>();
        assert_eq!(sg_task_footholds(r, 2, &mut back), sg_status::SG_OK);
        assert_eq!(back.yaw, [0.0; 3]);
        sg_plan_free(plan);
        sg_planner_free(planner);
        sg_skill_free(skill);
        sg_robot_free(r);
    }
}

#[test]
fn skills_from_arrays_equal_skills_from_files() {
    let robot = robot();
    let dir = CString::new(demos_dir().to_str().unwrap()).unwrap();
    // SAFETY: valid handles, strings and out-pointers; the arrays outlive the call.
    unsafe {
        let mut from_files = ptr::null_mut();
        let s = sg_skill_learn(robot, dir.as_ptr(), ptr::null(), 0, &mut from_files);
        assert_eq!(s, sg_status::SG_OK, "{:?}", text(sg_last_error_message()));
        let files = ["demo_1.csv", "demo_2.csv", "demo_3.csv", "demo_4.csv"];
        let rows: Vec<Vec<f64>> = files
            .iter()
            .map(|f| {
                let d = read_demo_csv(&demos_dir().join(f)).expect("shipped CSV");
                d.t.iter()
                    .zip(&d.eta)
                    .flat_map(|(t, e)| std::iter::once(*t).chain(e.iter().copied()))
                    .collect()
            })
            .collect();
        let demos: Vec<sg_demo> = rows
            .iter()
            .map(|r| sg_demo {
                rows: r.as_ptr(),
                samples: r.len() / 10,
                columns: 10,
            })
            .collect();
        let mut from_arrays = ptr::null_mut();
        let s = sg_skill_learn_arrays(
            robot,
            ptr::null(),
            demos.as_ptr(),
            demos.len(),
            sg_side::SG_SIDE_RIGHT as i32,
            ptr::null(),
            0,
            &mut from_arrays,
        );
        assert_eq!(s, sg_status::SG_OK, "{:?}", text(sg_last_error_message()));
        let (ra, sa) = plan_task2(robot, from_files);
        let (rb, sb) = plan_task2(robot, from_arrays);
        assert_eq!(ra.verified, 1);
        assert_eq!(sa, sb, "the same samples");
        assert_eq!(ra.desired_point_error_max_m, rb.desired_point_error_max_m);

        // Positions only: velocities and accelerations estimated; still a verified plan.
        let positions: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| r.chunks(10).flat_map(|c| c[..4].to_vec()).collect())
            .collect();
        let demos: Vec<sg_demo> = positions
            .iter()
            .map(|r| sg_demo {
                rows: r.as_ptr(),
                samples: r.len() / 4,
                columns: 4,
            })
            .collect();
        let mut from_positions = ptr::null_mut();
        let s = sg_skill_learn_arrays(
            robot,
            robot,
            demos.as_ptr(),
            demos.len(),
            sg_side::SG_SIDE_RIGHT as i32,
            c"safegait".as_ptr(),
            8,
            &mut from_positions,
        );
        assert_eq!(s, sg_status::SG_OK, "{:?}", text(sg_last_error_message()));
        let (rc, _) = plan_task2(robot, from_positions);
        assert_eq!(rc.verified, 1);

        // A bad value names its demonstration and row.
        let mut bad = rows[1].clone();
        bad[10 * 4 + 2] = f64::NAN;
        let demos = [
            demos[0],
            sg_demo {
                rows: bad.as_ptr(),
                samples: bad.len() / 10,
                columns: 10,
            },
        ];
        let mut none = ptr::null_mut();
        let s = sg_skill_learn_arrays(
            robot,
            ptr::null(),
            demos.as_ptr(),
            2,
            0,
            ptr::null(),
            0,
            &mut none,
        );
        assert_eq!(s, sg_status::SG_ERROR_INPUT);
        let e = last_error();
        assert_eq!(text(e.field).as_deref(), Some("demos[1].rows"));
        assert_eq!(e.line, 5);
        assert!(none.is_null());

        sg_skill_free(from_files);
        sg_skill_free(from_arrays);
        sg_skill_free(from_positions);
        sg_robot_free(robot);
    }
}

#[test]
fn errors_say_where() {
    let robot = robot();
    // SAFETY: valid handles, strings and out-pointers.
    unsafe {
        // A demonstration file with a bad number: file, line and column's field.
        let dir = std::env::temp_dir().join(format!("safegait-c-api-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["manifest.toml", "demo_2.csv", "demo_3.csv", "demo_4.csv"] {
            std::fs::copy(demos_dir().join(f), dir.join(f)).unwrap();
        }
        let csv = std::fs::read_to_string(demos_dir().join("demo_1.csv")).unwrap();
        let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
        lines[6] = lines[6].replacen("0.", "zero.", 1);
        std::fs::write(dir.join("demo_1.csv"), lines.join("\n") + "\n").unwrap();
        let c_dir = CString::new(dir.to_str().unwrap()).unwrap();
        let mut skill = ptr::null_mut();
        let s = sg_skill_learn(robot, c_dir.as_ptr(), ptr::null(), 0, &mut skill);
        assert_eq!(s, sg_status::SG_ERROR_INPUT);
        let e = last_error();
        assert!(text(e.file).unwrap().ends_with("demo_1.csv"), "{e:?}");
        assert_eq!(e.line, 7);
        assert!(text(e.message).unwrap().contains("demo_1.csv:7"));
        std::fs::remove_dir_all(&dir).unwrap();

        // An unknown robot: the field.
        let mut r = ptr::null_mut();
        assert_eq!(
            sg_robot_load(c"no-such-robot".as_ptr(), &mut r),
            sg_status::SG_ERROR_INPUT
        );
        assert_eq!(text(last_error().field).as_deref(), Some("robot"));

        // An infeasible request: step, phase, time and family.
        let mut skill = ptr::null_mut();
        let s = sg_skill_learn(robot, ptr::null(), ptr::null(), 0, &mut skill);
        assert_eq!(s, sg_status::SG_OK);
        let mut planner = ptr::null_mut();
        assert_eq!(sg_planner_new(skill, &mut planner), sg_status::SG_OK);
        let mut plan = ptr::null_mut();
        assert_eq!(sg_plan_new(&mut plan), sg_status::SG_OK);
        let mut eta = [0.0; 9];
        assert_eq!(
            sg_plan_eval(plan, 0.0, eta.as_mut_ptr()),
            sg_status::SG_ERROR_NO_PLAN
        );
        let mut f = std::mem::zeroed::<sg_footholds>();
        assert_eq!(sg_task_footholds(robot, 2, &mut f), sg_status::SG_OK);
        f.next[0] += 1.0;
        assert_eq!(
            sg_plan(planner, &f, ptr::null(), plan),
            sg_status::SG_ERROR_INFEASIBLE
        );
        let e = last_error();
        assert_eq!(e.status, sg_status::SG_ERROR_INFEASIBLE);
        assert_eq!(e.step, 2);
        assert!(text(e.phase).is_some());
        assert!(e.time_s.is_finite());
        assert_eq!(text(e.family).as_deref(), Some("step-length"));
        assert_eq!(text(e.field).as_deref(), Some("next"));
        assert!(text(e.constraint).is_some());

        // A bad side and a NaN state are input errors; a success clears the last error.
        f.next[0] -= 1.0;
        f.support = 7;
        assert_eq!(
            sg_plan(planner, &f, ptr::null(), plan),
            sg_status::SG_ERROR_INPUT
        );
        f.support = 0;
        let nan = [f64::NAN; 9];
        assert_eq!(
            sg_plan(planner, &f, nan.as_ptr(), plan),
            sg_status::SG_ERROR_INPUT
        );
        assert_eq!(sg_plan(planner, &f, ptr::null(), plan), sg_status::SG_OK);
        assert_eq!(last_error().status, sg_status::SG_OK);
        assert_eq!(text(sg_last_error_message()).as_deref(), Some(""));

        // NULLs are refused with the argument's name.
        assert_eq!(
            sg_plan(ptr::null_mut(), &f, ptr::null(), plan),
            sg_status::SG_ERROR_NULL
        );
        assert_eq!(text(last_error().field).as_deref(), Some("planner"));
        assert_eq!(
            sg_plan_report(plan, ptr::null_mut()),
            sg_status::SG_ERROR_NULL
        );
        assert_eq!(sg_robot_load(ptr::null(), &mut r), sg_status::SG_ERROR_NULL);
        sg_plan_free(ptr::null_mut());

        // The report as JSON, the snprintf-style length.
        let mut length = 0;
        assert_eq!(
            sg_plan_report_json(plan, ptr::null_mut(), 0, &mut length),
            sg_status::SG_OK
        );
        let mut buf = vec![0 as c_char; length + 1];
        assert_eq!(
            sg_plan_report_json(plan, buf.as_mut_ptr(), buf.len(), &mut length),
            sg_status::SG_OK
        );
        let json: serde_json::Value =
            serde_json::from_str(&text(buf.as_ptr()).unwrap()).expect("JSON");
        assert_eq!(json["verified"], true);
        assert!(
            json["active_constraints"]
                .as_array()
                .is_some_and(|a| !a.is_empty())
        );

        sg_plan_free(plan);
        sg_planner_free(planner);
        sg_skill_free(skill);
        sg_robot_free(robot);
    }
}

/// Two planners of one skill on two threads; the skill handle freed before them.
#[test]
fn a_skill_is_shared_by_its_planners() {
    struct Send<T>(T);
    // SAFETY: a planner may move to another thread (it is used by one thread at a time).
    unsafe impl<T> std::marker::Send for Send<T> {}
    let robot = robot();
    // SAFETY: valid handles and out-pointers; each planner and plan is used by one thread.
    unsafe {
        let mut skill = ptr::null_mut();
        assert_eq!(
            sg_skill_learn(robot, ptr::null(), ptr::null(), 0, &mut skill),
            sg_status::SG_OK
        );
        let mut planners = [ptr::null_mut(); 2];
        for p in &mut planners {
            assert_eq!(sg_planner_new(skill, p), sg_status::SG_OK);
        }
        sg_skill_free(skill);
        let mut f = std::mem::zeroed::<sg_footholds>();
        assert_eq!(sg_task_footholds(robot, 2, &mut f), sg_status::SG_OK);
        let threads: Vec<_> = planners
            .into_iter()
            .map(|p| {
                let p = Send(p);
                std::thread::spawn(move || {
                    let p = p;
                    let mut plan = ptr::null_mut();
                    assert_eq!(sg_plan_new(&mut plan), sg_status::SG_OK);
                    for _ in 0..5 {
                        assert_eq!(sg_plan(p.0, &f, ptr::null(), plan), sg_status::SG_OK);
                    }
                    let mut eta = [0.0; 9];
                    assert_eq!(sg_plan_eval(plan, 1.4, eta.as_mut_ptr()), sg_status::SG_OK);
                    sg_plan_free(plan);
                    sg_planner_free(p.0);
                    eta
                })
            })
            .collect();
        let ends: Vec<[f64; 9]> = threads.into_iter().map(|t| t.join().unwrap()).collect();
        assert_eq!(ends[0], ends[1]);
        sg_robot_free(robot);
    }
}

#[test]
fn a_replan_through_a_measured_state_meets_it_or_says_why_not() {
    let robot = robot();
    // SAFETY: valid handles and out-pointers throughout; `measured` holds 9 doubles.
    unsafe {
        let (skill, planner, plan) = learned(robot);
        let mut f = std::mem::zeroed::<sg_footholds>();
        assert_eq!(sg_task_footholds(robot, 2, &mut f), sg_status::SG_OK);
        assert_eq!(sg_plan(planner, &f, ptr::null(), plan), sg_status::SG_OK);
        let mut tt = 0.0;
        assert_eq!(sg_robot_step_time(robot, &mut tt), sg_status::SG_OK);
        // Just after the touchdown, the velocity kicked by a push.
        let t_s = 0.92 * tt;
        let (mut start, mut measured) = ([0.0; 9], [0.0; 9]);
        assert_eq!(
            sg_plan_eval(plan, 0.0, start.as_mut_ptr()),
            sg_status::SG_OK
        );
        assert_eq!(
            sg_plan_eval(plan, t_s, measured.as_mut_ptr()),
            sg_status::SG_OK
        );
        measured[3] += 0.04;
        measured[4] -= 0.05;
        let s = sg_plan_through(planner, &f, start.as_ptr(), t_s, measured.as_ptr(), plan);
        assert_eq!(s, sg_status::SG_OK, "{:?}", text(sg_last_error_message()));
        let mut at = [0.0; 9];
        assert_eq!(sg_plan_eval(plan, t_s, at.as_mut_ptr()), sg_status::SG_OK);
        for k in 0..6 {
            assert!(
                (at[k] - measured[k]).abs() < 1e-6,
                "k={k}: {} vs {}",
                at[k],
                measured[k]
            );
        }
        let mut r = sg_report::default();
        assert_eq!(sg_plan_report(plan, &mut r), sg_status::SG_OK);
        assert_eq!(r.verified, 1);
        // A time outside the first step names the field; a NULL state is refused.
        for bad in [0.0, tt, f64::NAN] {
            let s = sg_plan_through(planner, &f, start.as_ptr(), bad, measured.as_ptr(), plan);
            assert_eq!(s, sg_status::SG_ERROR_INPUT, "t = {bad}");
            assert_eq!(text(last_error().field).as_deref(), Some("state_at"));
        }
        let s = sg_plan_through(planner, &f, start.as_ptr(), t_s, ptr::null(), plan);
        assert_eq!(s, sg_status::SG_ERROR_NULL);
        assert_eq!(text(last_error().field).as_deref(), Some("measured"));
        // 2.5 m/s sideways: no plan passes through it.
        measured[4] -= 2.5;
        let s = sg_plan_through(planner, &f, start.as_ptr(), t_s, measured.as_ptr(), plan);
        assert!(
            matches!(
                s,
                sg_status::SG_ERROR_INFEASIBLE | sg_status::SG_ERROR_UNSAFE
            ),
            "{s:?}"
        );
        sg_plan_free(plan);
        sg_planner_free(planner);
        sg_skill_free(skill);
        sg_robot_free(robot);
    }
}
