// plan_task2.c with the C++ RAII wrapper: plan Task 2, sample it at 1 kHz, replan warm.
// Prints the same figures as plan_task2.c (the test suite compares them with Rust's).
#include <cmath>
#include <cstdio>
#include <iostream>

#include "safegait.hpp"

static void print_report(const char *prefix, const safegait::Plan &plan) {
    struct sg_report r = plan.report();
    std::printf("%s.verified %d\n", prefix, r.verified);
    std::printf("%s.duration_s %.17g\n", prefix, r.duration_s);
    std::printf("%s.desired_point_error_max_m %.17g\n", prefix, r.desired_point_error_max_m);
    std::printf("%s.violation_max_grid %.17g\n", prefix, r.violation_max_grid);
    std::printf("%s.violation_max_dense %.17g\n", prefix, r.violation_max_dense);
    std::printf("%s.dcm_error_max_m %.17g %.17g\n", prefix, r.dcm_error_max_m[0], r.dcm_error_max_m[1]);
    std::printf("%s.dcm_error_mean_m %.17g %.17g\n", prefix, r.dcm_error_mean_m[0], r.dcm_error_mean_m[1]);
    std::printf("%s.final_velocity_mps %.17g %.17g %.17g\n", prefix, r.final_velocity_mps[0],
                r.final_velocity_mps[1], r.final_velocity_mps[2]);
    std::printf("%s.cop_outside_support_max_m %.17g\n", prefix, r.cop_outside_support_max_m);
    std::printf("%s.qp %zu %zu %zu\n", prefix, r.qp_variables, r.qp_rows, r.qp_active);
    std::printf("%s.warnings %zu\n", prefix, r.warnings);
    for (size_t i = 0; i < r.qp_active; ++i)
        std::printf("%s.active %s\n", prefix, plan.active_constraint(i).c_str());
}

int main(int argc, char **argv) try {
    safegait::Robot robot("walker2");
    safegait::Skill skill(robot, argc > 1 ? argv[1] : "data/walker2");
    safegait::Planner planner(skill);
    safegait::Plan plan;

    const struct sg_footholds footholds = robot.task(2);
    safegait::check(planner.plan(footholds, nullptr, plan));
    print_report("task2", plan);

    const long steps = std::lround(plan.duration() * 1000.0);
    double eta[9], sum[9] = {0};
    for (long k = 0; k <= steps; ++k) {
        safegait::check(plan.eval(static_cast<double>(k) * 1e-3, eta));
        for (int i = 0; i < 9; ++i) sum[i] += eta[i];
    }
    std::printf("eval.samples %ld\neval.sum", steps + 1);
    for (double v : sum) std::printf(" %.17g", v);
    std::printf("\neval.end");
    for (double v : eta) std::printf(" %.17g", v);
    std::printf("\n");

    double state[9];
    plan.eval(0.0, state);
    state[3] += 0.005;
    state[4] -= 0.003;
    safegait::check(planner.plan(footholds, state, plan));
    print_report("replan", plan);
    plan.eval(0.5, eta);
    std::printf("replan.eta_0.5");
    for (double v : eta) std::printf(" %.17g", v);
    std::printf("\n");

    struct sg_footholds far = footholds;
    far.next[0] += 1.0;
    const enum sg_status s = planner.plan(far, nullptr, plan);
    struct sg_error_info e;
    sg_last_error(&e);
    std::printf("error.status %s\nerror.step %d\nerror.family %s\n", sg_status_name(s), e.step,
                e.family ? e.family : "-");
    return 0;
} catch (const safegait::Error &e) {
    std::cerr << e.what() << "\n";
    return 1;
}
