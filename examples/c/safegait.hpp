// A short C++17 RAII wrapper of safegait's C API (safegait.h): handles that free themselves,
// exceptions for setup errors, plain statuses on the control loop's hot path.
//
//   safegait::Robot robot("walker2");
//   safegait::Skill skill(robot, "data/walker2");
//   safegait::Planner planner(skill);      // shares the skill
//   safegait::Plan plan;                   // buffers reused by every replan
//   if (planner.plan(robot.task(2), nullptr, plan) == SG_OK) { double eta[9]; plan.eval(0.1, eta); }
#ifndef SAFEGAIT_HPP
#define SAFEGAIT_HPP

#include <memory>
#include <stdexcept>
#include <string>

#include "safegait.h"

namespace safegait {

// A failed call: its status and the thread's last error.
class Error : public std::runtime_error {
public:
    explicit Error(enum sg_status status)
        : std::runtime_error(std::string(sg_status_name(status)) + ": " + sg_last_error_message()),
          status_(status) {}
    enum sg_status status() const noexcept { return status_; }

private:
    enum sg_status status_;
};

inline void check(enum sg_status s) {
    if (s != SG_OK) throw Error(s);
}

namespace detail {
template <typename T, void (*Free)(T *)>
struct Deleter {
    void operator()(T *p) const noexcept { Free(p); }
};
template <typename T, void (*Free)(T *)>
using Handle = std::unique_ptr<T, Deleter<T, Free>>;
}  // namespace detail

class Robot {
public:
    // A built-in robot name or a robot TOML file.
    explicit Robot(const std::string &name_or_path) {
        struct sg_robot *r = nullptr;
        check(sg_robot_load(name_or_path.c_str(), &r));
        h_.reset(r);
    }
    // The footholds of the paper's task 1 or 2.
    struct sg_footholds task(int n) const {
        struct sg_footholds f{};
        check(sg_task_footholds(h_.get(), n, &f));
        return f;
    }
    const struct sg_robot *get() const noexcept { return h_.get(); }

private:
    detail::Handle<struct sg_robot, sg_robot_free> h_;
};

class Skill {
public:
    // Learn from a demonstrations directory (empty: the shipped Walker2 set).
    Skill(const Robot &robot, const std::string &demos_dir = "") {
        struct sg_skill *s = nullptr;
        check(sg_skill_learn(robot.get(), demos_dir.empty() ? nullptr : demos_dir.c_str(),
                             nullptr, 0, &s));
        h_.reset(s);
    }
    const struct sg_skill *get() const noexcept { return h_.get(); }

private:
    detail::Handle<struct sg_skill, sg_skill_free> h_;
};

class Plan {
public:
    Plan() {
        struct sg_plan *p = nullptr;
        check(sg_plan_new(&p));
        h_.reset(p);
    }
    // eta(t) = [c, dc, ddc] (world frame) into out; no allocation.
    enum sg_status eval(double t, double out[9]) const noexcept { return sg_plan_eval(h_.get(), t, out); }
    struct sg_report report() const {
        struct sg_report r{};
        check(sg_plan_report(h_.get(), &r));
        return r;
    }
    double duration() const {
        double d = 0.0;
        check(sg_plan_duration(h_.get(), &d));
        return d;
    }
    std::string active_constraint(size_t i) const {
        size_t n = 0;
        check(sg_plan_active_constraint(h_.get(), i, nullptr, 0, &n));
        std::string s(n + 1, '\0');
        check(sg_plan_active_constraint(h_.get(), i, &s[0], s.size(), &n));
        s.resize(n);
        return s;
    }
    struct sg_plan *get() noexcept { return h_.get(); }
    const struct sg_plan *get() const noexcept { return h_.get(); }

private:
    detail::Handle<struct sg_plan, sg_plan_free> h_;
};

class Planner {
public:
    explicit Planner(const Skill &skill) {
        struct sg_planner *p = nullptr;
        check(sg_planner_new(skill.get(), &p));
        h_.reset(p);
    }
    // Plan into `plan` (its buffers reused); `state` is 9 doubles or nullptr. Returns the
    // status (no exception: for the control loop).
    enum sg_status plan(const struct sg_footholds &footholds, const double *state, Plan &plan) noexcept {
        return sg_plan(h_.get(), &footholds, state, plan.get());
    }
    // Replan the window through `measured` (9 doubles) at `t_s` s into it (0 < t_s < T):
    // after a touchdown or a push; the plan holds from `t_s` on (sg_plan_through).
    enum sg_status plan_through(const struct sg_footholds &footholds, const double *state,
                                double t_s, const double *measured, Plan &plan) noexcept {
        return sg_plan_through(h_.get(), &footholds, state, t_s, measured, plan.get());
    }

private:
    detail::Handle<struct sg_planner, sg_planner_free> h_;
};

}  // namespace safegait

#endif  // SAFEGAIT_HPP
