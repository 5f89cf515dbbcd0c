//! The C API's control-loop calls allocate nothing: `sg_plan` into the same plan after the
//! first, `sg_plan_eval`, `sg_plan_report` and `sg_plan_active_constraint` (a counting
//! global allocator of this test binary counts the allocations on the calling thread).

// The global allocator and the C calls are `unsafe`.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ptr;
use std::sync::atomic::{AtomicU64, Ordering};

use safegait_c::*;

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, p: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        count();
        // SAFETY: `p` came from `System` with `layout`.
        unsafe { System.realloc(p, layout, size) }
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: `p` came from `System` with `layout`.
        unsafe { System.dealloc(p, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (r, ALLOCATIONS.load(Ordering::Relaxed) - before)
}

#[test]
fn the_control_loop_calls_allocate_nothing() {
    // SAFETY: every pointer handed to the API is valid for the call (locals and handles).
    unsafe {
        let mut robot = ptr::null_mut();
        assert_eq!(
            sg_robot_load(c"walker2".as_ptr(), &mut robot),
            sg_status::SG_OK
        );
        let mut skill = ptr::null_mut();
        let status = sg_skill_learn(robot, ptr::null(), ptr::null(), 0, &mut skill);
        assert_eq!(status, sg_status::SG_OK);
        let mut planner = ptr::null_mut();
        assert_eq!(sg_planner_new(skill, &mut planner), sg_status::SG_OK);
        let mut plan = ptr::null_mut();
        assert_eq!(sg_plan_new(&mut plan), sg_status::SG_OK);
        let mut f = std::mem::zeroed::<sg_footholds>();
        assert_eq!(sg_task_footholds(robot, 2, &mut f), sg_status::SG_OK);
        // The first two plans size the buffers.
        assert_eq!(sg_plan(planner, &f, ptr::null(), plan), sg_status::SG_OK);
        let mut state = [0.0; 9];
        assert_eq!(
            sg_plan_eval(plan, 0.0, state.as_mut_ptr()),
            sg_status::SG_OK
        );
        assert_eq!(sg_plan(planner, &f, state.as_ptr(), plan), sg_status::SG_OK);
        let ((), count) = allocations(|| {
            for k in 0..100 {
                let mut s = state;
                s[3] += 0.0001 * (k % 7) as f64;
                s[4] -= 0.0001 * (k % 5) as f64;
                let mut g = f;
                g.next[0] += 0.001 * (k % 11) as f64;
                assert_eq!(sg_plan(planner, &g, s.as_ptr(), plan), sg_status::SG_OK);
                let mut report = sg_report::default();
                assert_eq!(sg_plan_report(plan, &mut report), sg_status::SG_OK);
                assert_eq!(report.verified, 1);
                let mut name = [0 as std::ffi::c_char; 96];
                let mut length = 0;
                for i in 0..report.qp_active {
                    let st = sg_plan_active_constraint(
                        plan,
                        i,
                        name.as_mut_ptr(),
                        name.len(),
                        &mut length,
                    );
                    assert_eq!(st, sg_status::SG_OK);
                }
                let mut eta = [0.0; 9];
                for j in 0..=1400 {
                    sg_plan_eval(plan, j as f64 * 1e-3, eta.as_mut_ptr());
                }
            }
        });
        assert_eq!(
            count, 0,
            "{count} allocations in 100 warm replans through the C API"
        );
        // A failure allocates its message (not the hot path) and is readable.
        assert_eq!(
            sg_plan_eval(ptr::null(), 0.0, state.as_mut_ptr()),
            sg_status::SG_ERROR_NULL
        );
        let mut info = std::mem::zeroed::<sg_error_info>();
        assert_eq!(sg_last_error(&mut info), sg_status::SG_OK);
        assert_eq!(info.status, sg_status::SG_ERROR_NULL);
        let field = std::ffi::CStr::from_ptr(info.field);
        assert_eq!(field.to_str().unwrap(), "plan");
        sg_plan_free(plan);
        sg_planner_free(planner);
        sg_skill_free(skill);
        sg_robot_free(robot);
    }
}
