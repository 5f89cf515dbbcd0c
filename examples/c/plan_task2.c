/*
 * Plan the paper's Task 2 with safegait's C API and sample the plan at 1 kHz, as a control
 * loop would.
 *
 *   plan_task2 [DEMOS_DIR]    (default: data/walker2, the shipped demonstrations)
 *
 * Prints one figure per line, `name value...` with 17 significant digits (the test suite
 * compares them with the Rust API's: crates/safegait-c/tests/c_example.rs). Build and link:
 * docs/c-api.md.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "safegait.h"

/* Print the thread's last error and leave. */
static int fail(const char *what, enum sg_status status) {
    struct sg_error_info e;
    sg_last_error(&e);
    fprintf(stderr, "%s: %s: %s\n", what, sg_status_name(status), e.message);
    if (e.file) fprintf(stderr, "  file %s, line %zu\n", e.file, e.line);
    if (e.field) fprintf(stderr, "  field %s\n", e.field);
    if (e.step) fprintf(stderr, "  step %d, phase %s, t = %.3f s, family %s\n", e.step,
                        e.phase, e.time_s, e.family);
    return 1;
}

static void print_report(const char *prefix, const struct sg_plan *plan) {
    struct sg_report r;
    if (sg_plan_report(plan, &r) != SG_OK) return;
    printf("%s.verified %d\n", prefix, r.verified);
    printf("%s.duration_s %.17g\n", prefix, r.duration_s);
    printf("%s.desired_point_error_max_m %.17g\n", prefix, r.desired_point_error_max_m);
    printf("%s.violation_max_grid %.17g\n", prefix, r.violation_max_grid);
    printf("%s.violation_max_dense %.17g\n", prefix, r.violation_max_dense);
    printf("%s.dcm_error_max_m %.17g %.17g\n", prefix, r.dcm_error_max_m[0], r.dcm_error_max_m[1]);
    printf("%s.dcm_error_mean_m %.17g %.17g\n", prefix, r.dcm_error_mean_m[0],
           r.dcm_error_mean_m[1]);
    printf("%s.final_velocity_mps %.17g %.17g %.17g\n", prefix, r.final_velocity_mps[0],
           r.final_velocity_mps[1], r.final_velocity_mps[2]);
    printf("%s.cop_outside_support_max_m %.17g\n", prefix, r.cop_outside_support_max_m);
    printf("%s.qp %zu %zu %zu\n", prefix, r.qp_variables, r.qp_rows, r.qp_active);
    printf("%s.warnings %zu\n", prefix, r.warnings);
    for (size_t i = 0; i < r.qp_active; ++i) {
        char name[128];
        size_t length = 0;
        sg_plan_active_constraint(plan, i, name, sizeof name, &length);
        printf("%s.active %s\n", prefix, name);
    }
}

int main(int argc, char **argv) {
    const char *demos = argc > 1 ? argv[1] : "data/walker2";
    struct sg_robot *robot = NULL;
    struct sg_skill *skill = NULL;
    struct sg_planner *planner = NULL;
    struct sg_plan *plan = NULL;
    enum sg_status s;

    /* Once, before the control loop: the robot, the skill, a planner and a plan. */
    if ((s = sg_robot_load("walker2", &robot)) != SG_OK) return fail("robot", s);
    if ((s = sg_skill_learn(robot, demos, NULL, 0, &skill)) != SG_OK) return fail("learn", s);
    if ((s = sg_planner_new(skill, &planner)) != SG_OK) return fail("planner", s);
    sg_skill_free(skill); /* the planner keeps its share of the skill */
    if ((s = sg_plan_new(&plan)) != SG_OK) return fail("plan", s);

    struct sg_footholds footholds;
    if ((s = sg_task_footholds(robot, 2, &footholds)) != SG_OK) return fail("task", s);
    if ((s = sg_plan(planner, &footholds, NULL, plan)) != SG_OK) return fail("sg_plan", s);
    print_report("task2", plan);

    /* The control loop: the CoM reference at 1 kHz (no allocation per sample). */
    double duration = 0.0;
    sg_plan_duration(plan, &duration);
    long steps = lround(duration * 1000.0);
    double eta[9], sum[9] = {0};
    for (long k = 0; k <= steps; ++k) {
        if ((s = sg_plan_eval(plan, (double)k * 1e-3, eta)) != SG_OK) return fail("eval", s);
        for (int i = 0; i < 9; ++i) sum[i] += eta[i];
    }
    printf("eval.samples %ld\n", steps + 1);
    printf("eval.sum");
    for (int i = 0; i < 9; ++i) printf(" %.17g", sum[i]);
    printf("\neval.end");
    for (int i = 0; i < 9; ++i) printf(" %.17g", eta[i]);
    printf("\n");

    /* A warm replan from a measured state (here: the plan's start, 5 mm/s faster in x and
       3 mm/s slower in y), into the same plan: its buffers are reused, nothing allocated. */
    double state[9];
    sg_plan_eval(plan, 0.0, state);
    state[3] += 0.005;
    state[4] -= 0.003;
    if ((s = sg_plan(planner, &footholds, state, plan)) != SG_OK) return fail("replan", s);
    print_report("replan", plan);
    sg_plan_eval(plan, 0.5, eta);
    printf("replan.eta_0.5");
    for (int i = 0; i < 9; ++i) printf(" %.17g", eta[i]);
    printf("\n");

    /* Errors are statuses with a message: a foothold out of reach. */
    struct sg_footholds far = footholds;
    far.next[0] += 1.0;
    s = sg_plan(planner, &far, NULL, plan);
    struct sg_error_info e;
    sg_last_error(&e);
    printf("error.status %s\n", sg_status_name(s));
    printf("error.step %d\n", e.step);
    printf("error.family %s\n", e.family ? e.family : "-");

    sg_plan_free(plan);
    sg_planner_free(planner);
    sg_robot_free(robot);
    return 0;
}
