"""The API's shapes, dtypes and attributes, and the physics of a sampled plan recomputed
independently with NumPy (eqs. 7-9 of the paper) from the CoM alone."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
import pytest
import safegait as sg
from conftest import REPO

tomllib = pytest.importorskip("tomllib") if sys.version_info >= (3, 11) else None


def test_robot_attributes_are_the_robot_file(walker2: sg.Robot) -> None:
    if tomllib is None:
        pytest.skip("tomllib needs Python 3.11")
    f = tomllib.loads((REPO / "robots" / "walker2.toml").read_text())
    assert walker2.name == f["name"] == "walker2"
    assert walker2.step_time_s == f["gait"]["step_time_s"]
    assert walker2.nominal_com_height_m == f["gait"]["nominal_com_height_m"]
    assert walker2.double_support_time_s == pytest.approx(
        f["gait"]["double_support_ratio"] * f["gait"]["step_time_s"]
    )
    assert walker2.step_length_m == (
        f["step_limits"]["length_min_m"],
        f["step_limits"]["length_max_m"],
    )
    assert walker2.step_width_right_m == (
        f["step_limits"]["width_min_m"],
        f["step_limits"]["width_max_m"],
    )
    assert walker2.foot_x_m == (f["foot"]["x_min_m"], f["foot"]["x_max_m"])
    assert walker2.omega_per_s == (f["omega"]["min_per_s"], f["omega"]["max_per_s"])
    assert walker2.height_m == (f["height"]["min_m"], f["height"]["max_m"])
    assert walker2.friction_coefficient == f["friction_coefficient"]
    assert walker2.omega0_per_s == pytest.approx(np.sqrt(walker2.gravity_mps2 / 0.61))
    # Round trip through TOML text; equality by value.
    assert sg.Robot.from_toml(walker2.to_toml()) == walker2
    assert sg.Robot.from_file(REPO / "robots" / "walker2.toml") == walker2
    assert sg.Robot.load("coman") != walker2
    assert set(sg.BUILTIN_ROBOTS) >= {"walker2", "coman"}


def test_task_footholds_are_the_papers(walker2: sg.Robot) -> None:
    w = walker2.nominal_step_width_m
    f = sg.Footholds.for_task("task2", walker2)
    np.testing.assert_allclose(f.previous, [0.0, w / 2, 0.0])
    np.testing.assert_allclose(f.current, [0.25, -w / 2, 0.07])
    np.testing.assert_allclose(f.next, [0.45, w / 2, 0.0])
    assert f.support == "right" and f.task == "task2"
    g = sg.Footholds(f.previous, f.current, f.next)
    assert g == f and g.task is None
    m = f.mirrored()
    assert m.support == "left" and m.current[1] == pytest.approx(w / 2)
    for a in (f.previous, f.current, f.next):
        assert a.shape == (3,) and a.dtype == np.float64


@pytest.fixture(scope="module")
def plan2(skill: sg.Skill) -> sg.Plan:
    return skill.planner().plan(task="task2")


def test_sample_shapes_and_dtypes(plan2: sg.Plan, skill: sg.Skill) -> None:
    s = plan2.sample()
    T2 = 2 * skill.robot.step_time_s
    n = int(round(T2 / 0.001)) + 1
    assert plan2.duration == pytest.approx(T2)
    shapes = {
        "t": (n,),
        "eta": (n, 9),
        "com": (n, 3),
        "com_vel": (n, 3),
        "com_acc": (n, 3),
        "dcm": (n, 2),
        "cop": (n, 2),
        "dcm_lo": (n, 2),
        "dcm_hi": (n, 2),
        "phase": (n,),
        "support_z": (n,),
        "omega": (n,),
    }
    assert set(s) == set(shapes)
    for k, shape in shapes.items():
        assert s[k].shape == shape, k
        if k != "phase":
            assert s[k].dtype == np.float64, k
            assert s[k].flags["C_CONTIGUOUS"]
    assert s["phase"].dtype.kind == "U"
    assert s["t"][0] == 0.0 and s["t"][-1] == pytest.approx(T2, abs=1e-12)
    np.testing.assert_allclose(np.diff(s["t"]), 0.001, atol=1e-12)
    np.testing.assert_array_equal(s["com"], s["eta"][:, 0:3])
    np.testing.assert_array_equal(s["com_vel"], s["eta"][:, 3:6])
    np.testing.assert_array_equal(s["com_acc"], s["eta"][:, 6:9])
    # Phases in time order, each a block, at the times of eq. (18).
    T, Td = skill.robot.step_time_s, skill.robot.double_support_time_s
    names, first = np.unique(s["phase"], return_index=True)
    order = [str(names[i]) for i in np.argsort(first)]
    assert order == ["ds1", "ss1", "ds2", "ss2"]
    for name, (lo, hi) in {
        "ds1": (0, Td / 2),
        "ss1": (Td / 2, T - Td / 2),
        "ds2": (T - Td / 2, T + Td / 2),
        "ss2": (T + Td / 2, 2 * T),
    }.items():
        t = s["t"][s["phase"] == name]
        assert lo - 1e-9 <= t.min() and t.max() <= hi + 1e-9, name


def test_eval_and_coarser_sampling_agree_with_the_samples(plan2: sg.Plan) -> None:
    s = plan2.sample()
    for k in (0, 1, 137, 700, 1399, 1400):
        e = plan2.eval(float(s["t"][k]))
        assert e.shape == (9,) and e.dtype == np.float64
        np.testing.assert_allclose(e, s["eta"][k], atol=1e-12)
        assert plan2.phase(float(s["t"][k])) == s["phase"][k]
        (xl, xh), (yl, yh) = plan2.dcm_bounds(float(s["t"][k]))
        np.testing.assert_allclose([xl, yl], s["dcm_lo"][k], atol=1e-12)
        np.testing.assert_allclose([xh, yh], s["dcm_hi"][k], atol=1e-12)
    c = plan2.sample(dt=0.01)
    assert c["t"].shape == (141,)
    for key in ("eta", "dcm", "cop", "dcm_lo", "dcm_hi", "support_z", "omega"):
        np.testing.assert_allclose(c[key], s[key][::10], atol=1e-9, err_msg=key)
    # Outside [0, 2T], eval holds the ends.
    np.testing.assert_array_equal(plan2.eval(-1.0), plan2.eval(0.0))
    np.testing.assert_array_equal(plan2.eval(99.0), plan2.eval(plan2.duration))


def test_dcm_and_cop_follow_from_the_com(plan2: sg.Plan, skill: sg.Skill) -> None:
    """omega = sqrt((ddc_z + g) / (c_z - z_support)) (eq. 8), DCM = c + dc / omega (eq. 9),
    CoP = c - ddc / omega^2 (eq. 7), recomputed from the CoM samples."""
    s = plan2.sample()
    g = skill.robot.gravity_mps2
    c, dc, ddc = s["com"], s["com_vel"], s["com_acc"]
    omega = np.sqrt((ddc[:, 2] + g) / (c[:, 2] - s["support_z"]))
    np.testing.assert_allclose(omega, s["omega"], rtol=1e-12)
    np.testing.assert_allclose(s["dcm"], c[:, :2] + dc[:, :2] / omega[:, None], atol=1e-12)
    np.testing.assert_allclose(s["cop"], c[:, :2] - ddc[:, :2] / omega[:, None] ** 2, atol=1e-12)
    lo, hi = skill.robot.omega_per_s
    assert np.all(omega >= lo - 1e-6) and np.all(omega <= hi + 1e-6)


def test_the_plan_is_safe_and_stops(plan2: sg.Plan) -> None:
    """The DCM stays within its capture bounds at every millisecond; in the second single
    support the bounds are the next foot's zero-step region (around the next foothold),
    and the plan ends at rest over the next foothold."""
    s = plan2.sample()
    assert np.all(s["dcm"] >= s["dcm_lo"] - 1e-6)
    assert np.all(s["dcm"] <= s["dcm_hi"] + 1e-6)
    assert np.all(s["dcm_lo"] < s["dcm_hi"])
    nxt = plan2.footholds.next
    ss2 = s["phase"] == "ss2"
    assert np.all(s["dcm_lo"][ss2] <= nxt[:2]) and np.all(nxt[:2] <= s["dcm_hi"][ss2])
    assert np.max(np.abs(s["com_vel"][-1])) < 1e-6
    assert np.hypot(*(s["com"][-1, :2] - nxt[:2])) < 0.02
    # Support height: the current foothold's in single support of the first step, the
    # next's in the second.
    np.testing.assert_allclose(s["support_z"][s["phase"] == "ss1"], plan2.footholds.current[2])
    np.testing.assert_allclose(s["support_z"][ss2], nxt[2])


def test_report_is_a_plain_dict(plan2: sg.Plan) -> None:
    r = plan2.report
    assert isinstance(r, dict) and r is not plan2.report  # a new dict each time
    assert r["verified"] is True and r["robot"] == "walker2" and r["task"] == "task2"
    assert r["footholds"]["next"] == list(plan2.footholds.next)
    assert r["timing_ms"]["plan"] > 0 and isinstance(r["qp"]["rows"], int)
    assert r["violation_max_dense"] <= 1e-4


def test_skill_properties_and_help(skill: sg.Skill) -> None:
    assert skill.formulation == "safegait" and skill.demonstrations == 4
    assert skill.components == 8 and skill.basis_rank > 0 and skill.learn_ms > 0
    ref = skill.reference()
    n = ref["t"].shape[0]
    assert ref["mean"].shape == (n, 9) and ref["cov"].shape == (n, 9, 9)
    np.testing.assert_allclose(ref["cov"], ref["cov"].transpose(0, 2, 1), atol=1e-12)
    doc = sg.Skill.learn.__doc__ or ""
    for word in ("demos", "(n, 10)", "(n, 4)", "source_robot", "formulation", "InputError"):
        assert word in doc, word
    assert "m/s" in (sg.Plan.sample.__doc__ or "")
    assert sg.__version__.count(".") == 2


def test_footholds_with_a_heading_turn_the_plan(skill: sg.Skill) -> None:
    """Footholds of four numbers (issue 16): the Task 2 request turned about z by 0.7 rad
    (positions rotated here with NumPy, every heading 0.7) gives the Task 2 plan rotated
    with them; four numbers with yaw 0 give the three-number plan bit for bit."""
    prev, cur, nxt = [0.0, 0.1, 0.0], [0.25, -0.1, 0.07], [0.45, 0.1, 0.0]
    planner = skill.planner()
    base = planner.plan(prev, cur, nxt, support="right").sample()
    same = planner.plan(prev + [0.0], cur + [0.0], nxt + [0.0], support="right").sample()
    assert np.array_equal(base["com"], same["com"])
    a = 0.7
    rot = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    turned = [list(rot @ np.array(p)) + [a] for p in (prev, cur, nxt)]
    fh = sg.Footholds(turned[0], turned[1], turned[2], support="right")
    assert np.allclose(fh.yaw, [a, a, a])
    plan = planner.plan(fh)
    got = plan.sample()
    assert plan.report["verified"]
    assert np.max(np.abs(got["com"] - base["com"] @ rot.T)) <= 1e-9
    assert np.max(np.abs(got["com_vel"] - base["com_vel"] @ rot.T)) <= 1e-9


def test_a_plan_through_a_state_inside_the_window(skill: sg.Skill, walker2: sg.Robot) -> None:
    """``state_at=(t_s, state)``: the plan meets the state's position and velocity at t_s
    (read back with ``eval``); a time outside the first step or a malformed state is an
    ``InputError`` naming ``state_at``; a state no plan can pass through is refused."""
    planner = skill.planner()
    base = planner.plan(task="task2")
    t_s = walker2.step_time_s - 0.5 * walker2.double_support_time_s + 0.005
    s = base.eval(t_s).copy()
    s[3] += 0.04
    s[4] -= 0.05
    plan = planner.plan(task="task2", state=base.eval(0.0), state_at=(t_s, s))
    assert plan.verified
    assert np.max(np.abs(plan.eval(t_s)[:6] - s[:6])) <= 1e-6
    # The part before t_s is free: the plan does not go through the base plan's state there.
    assert np.max(np.abs(plan.eval(0.5 * t_s)[:6] - base.eval(0.5 * t_s)[:6])) > 1e-6
    for bad in [(0.0, s), (walker2.step_time_s, s), (float("nan"), s)]:
        with pytest.raises(sg.InputError) as info:
            planner.plan(task="task2", state_at=bad)
        assert info.value.field == "state_at", info.value
    malformed: list[Any] = [(t_s, s[:6]), (t_s,), "0.5", (t_s, [float("nan")] * 9)]
    for wrong in malformed:
        with pytest.raises(sg.InputError) as info:
            planner.plan(task="task2", state_at=wrong)
        assert info.value.field == "state_at", info.value
    kicked = s.copy()
    kicked[4] -= 2.5
    with pytest.raises((sg.InfeasibleError, sg.UnsafePlanError)):
        planner.plan(task="task2", state=base.eval(0.0), state_at=(t_s, kicked))
