//! No heap allocation on the control loop's hot path (issue 19): a verified warm replan into
//! the same plan allocates nothing after the first, and `Plan::eval_into` never does. A
//! counting global allocator (this test binary's own) counts the allocations of the
//! measured calls on the measuring thread: a count, not a time.
//!
//! `SAFEGAIT_ALLOC_TRACE=1` prints a backtrace at every counted allocation (to find one).

// The global allocator is the one piece of `unsafe` here: it forwards to the system's.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use nalgebra::Vector3;
use safegait::prelude::*;
use safegait::util::rng::Rng;

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
/// `SAFEGAIT_ALLOC_TRACE` is set (read before counting starts: reading it allocates).
static TRACE: AtomicBool = AtomicBool::new(false);

thread_local! {
    /// Count this thread's allocations (the test harness runs other tests on other threads).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    /// Inside the tracing of an allocation (which allocates itself).
    static TRACING: Cell<bool> = const { Cell::new(false) };
}

impl Counting {
    fn count(&self) {
        if COUNTING.with(Cell::get) && !TRACING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
            if TRACE.load(Ordering::Relaxed) {
                TRACING.with(|t| t.set(true));
                eprintln!(
                    "allocation:\n{}",
                    std::backtrace::Backtrace::force_capture()
                );
                TRACING.with(|t| t.set(false));
            }
        }
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator; counting touches only
// an atomic and thread-local cells (no allocation).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        self.count();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        self.count();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        self.count();
        // SAFETY: `ptr` was allocated by `System` (through this allocator) with `layout`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` (through this allocator) with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations `f` makes on this thread.
fn allocations<R>(f: impl FnOnce() -> R) -> (R, u64) {
    TRACE.store(
        std::env::var_os("SAFEGAIT_ALLOC_TRACE").is_some(),
        Ordering::Relaxed,
    );
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (r, ALLOCATIONS.load(Ordering::Relaxed) - before)
}

/// Seeded Task 2 replans as in `safegait bench`: footholds moved by up to 2 cm in x and
/// 0.9 cm in y, and as the current state the start of that request's own nominal plan with
/// the CoM velocity perturbed by up to 1 cm/s.
fn replans(skill: &Arc<Skill>, count: usize, seed: u64) -> Vec<PlanRequest> {
    let mut rng = Rng::new(seed);
    let base = Task::Task2.footholds(skill.robot());
    (0..count)
        .map(|_| {
            let mut f = base;
            for p in [&mut f.current, &mut f.next] {
                *p += Vector3::new(
                    rng.uniform_in(-0.02, 0.02),
                    rng.uniform_in(-0.009, 0.009),
                    0.0,
                );
            }
            let mut state = skill
                .plan(&PlanRequest::new(f))
                .expect("nominal plan")
                .eval(0.0);
            for k in 3..6 {
                state[k] += rng.uniform_in(-0.01, 0.01);
            }
            PlanRequest {
                initial_state: Some(state),
                ..PlanRequest::new(f)
            }
        })
        .collect()
}

fn skill() -> Arc<Skill> {
    Skill::builder(Robot::walker2()).learn().expect("learn")
}

#[test]
fn warm_replans_allocate_nothing_after_the_first() {
    let skill = skill();
    let requests = replans(&skill, 300, 1);
    let mut planner = skill.planner();
    let mut plan = planner.plan(&requests[0]).expect("first plan");
    // The first replan into `plan` may still grow buffers (the planner's spare rows).
    planner.plan_into(&requests[1], &mut plan).expect("replan");
    let (verified, count) = allocations(|| {
        let mut verified = 0;
        for req in &requests[2..] {
            if planner.plan_into(req, &mut plan).is_ok() && plan.report.verified {
                verified += 1;
            }
        }
        verified
    });
    assert_eq!(verified, requests.len() - 2, "every replan verifies");
    assert_eq!(
        count,
        0,
        "{count} allocations in {} warm replans",
        requests.len() - 2
    );
    // The plan is the one `plan` makes (same coefficients, samples and report).
    let last = requests.last().expect("requests");
    let mut fresh = skill.planner();
    let reference = fresh.plan(last).expect("plan");
    let mut again = skill.planner();
    let mut into = again.plan(&requests[0]).expect("plan");
    again.forget();
    again.plan_into(last, &mut into).expect("plan into");
    assert_eq!(reference.coefficients(), into.coefficients());
    assert_eq!(reference.samples, into.samples);
    assert_eq!(reference.dcm, into.dcm);
    assert_eq!(reference.cop, into.cop);
    assert_eq!(reference.footholds, into.footholds);
    let json = |p: &Plan| {
        let mut v = serde_json::to_value(&p.report).expect("json");
        v.as_object_mut().expect("object").remove("timing_ms");
        v
    };
    assert_eq!(json(&reference), json(&into));
}

#[test]
fn evaluating_a_plan_allocates_nothing() {
    let skill = skill();
    let plan = skill
        .plan(&PlanRequest::new(Task::Task2.footholds(skill.robot())))
        .expect("plan");
    let steps = (plan.duration() * 1000.0).round() as usize;
    let (sum, count) = allocations(|| {
        let mut eta = [0.0; 9];
        let mut sum = 0.0;
        for k in 0..=steps {
            plan.eval_into(k as f64 * 1e-3, &mut eta);
            sum += eta[0];
        }
        sum
    });
    assert!(sum.is_finite());
    assert_eq!(count, 0, "{count} allocations in {} evaluations", steps + 1);
}

#[test]
fn the_counter_counts() {
    let (v, count) = allocations(|| vec![1u8; 16]);
    assert_eq!(v.len(), 16);
    assert_eq!(count, 1);
}
