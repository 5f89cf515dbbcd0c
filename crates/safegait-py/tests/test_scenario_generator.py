"""`sg.Scenario` (a scenario as the library reads it), `sg.Generator` (the baselines) and the
planner's `project_uncapturable_state`: checked against the CLI's files and against
`sg.walk`'s own receding horizon, replayed here plan by plan from Python."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np
import pytest
import safegait as sg
from conftest import REPO, run_cli

G1_PUSH = str(REPO / "scenarios" / "g1-push.toml")


def read_rows(path: Path) -> list[dict[str, str]]:
    """A CSV file's records, past its units line (any line starting with #)."""
    with path.open(newline="") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def test_scenario_is_what_the_cli_walks(cli: Path, tmp_path: Path) -> None:
    run_cli(cli, "walk", "coman-push", "--out", str(tmp_path), "--no-plots", ok=(0, 3))
    sc = sg.Scenario.load("coman-push")
    rows = read_rows(tmp_path / "footsteps.csv")
    fh = sc.footholds
    assert len(fh) == len(rows) == sc.cycles + 2
    for f, r in zip(fh, rows):
        assert f["index"] == int(r["index"])
        assert f["side"] == r["side"]
        assert np.allclose(f["position"], [float(r[a]) for a in "xyz"], atol=5e-7)
        assert f["step_time_s"] == pytest.approx(float(r["step_time_s"]), abs=5e-4)
        assert f["double_support_ratio"] == pytest.approx(float(r["double_support_ratio"]))
        assert f["com_height_m"] == pytest.approx(float(r["com_height_m"]), abs=5e-7)
    walk = sg.walk("coman-push")
    s = walk.summary
    assert [p["time_s"] for p in sc.pushes] == [p["time_s"] for p in s["pushes"]]
    for a, b in zip(sc.pushes, s["pushes"]):
        assert np.allclose(a["delta_v_mps"], b["delta_v_mps"], atol=1e-12)
        assert a["direction"] == b["direction"]
    assert sc.mass_kg == s["mass_kg"]
    assert sc.brake_time_s == s["brake_time_s"]
    assert sc.robot.name == s["robot"] and sc.formulation == s["formulation"]
    # The walk starts at the scenario's initial state (at rest): the first simulated tick.
    if sc.initial_state is not None:
        assert np.allclose(sc.initial_state[:3], walk.com[0], atol=1e-12)
        assert np.allclose(sc.initial_state[3:], 0.0)
    assert sc.cycle_starts[:2] == [0.0, pytest.approx(sc.robot.step_time_s)]
    assert sc.push_sweep_time_s == sc.pushes[0]["time_s"]
    assert sc.components == 8 and sc.source_robot.name == "walker2"
    demos = sc.demonstrations()
    assert len(demos) >= 2 and all(d.shape[1] == 10 for d in demos)
    assert demos[0][0, 0] == 0.0
    assert demos[0][-1, 0] == pytest.approx(2 * sc.source_robot.step_time_s)
    with pytest.raises(sg.InputError):
        sg.Scenario.load("no-such-scenario")


Planner = Union[sg.Planner, sg.Generator]


def replay_open_loop(sc: sg.Scenario, planner: Planner, walk: sg.WalkResult) -> list[float]:
    """Plan every executed cycle as `walk --open-loop` does (each from the previous plan's
    state at T) and return, per cycle, the largest difference from the walk's reference
    CoM (m)."""
    fh = sc.footholds
    starts = [p["start_s"] for p in walk.summary["plan_details"]]
    t = walk.t
    state: Optional[Any] = sc.initial_state
    worst: list[float] = []
    for k, t0 in enumerate(starts):
        a, b, c = fh[k], fh[k + 1], fh[k + 2]
        try:
            plan: Any = planner.plan(
                a["position"],
                b["position"],
                c["position"],
                support=b["side"],
                state=state,
                com_heights=[a["com_height_m"], b["com_height_m"], c["com_height_m"]],
            )
        except sg.NotCapturableError as e:
            plan = e.plan
        t1 = starts[k + 1] if k + 1 < len(starts) else t0 + plan.duration
        sel = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
        ref = np.array([plan.eval(float(x - t0))[:3] for x in t[sel]])
        worst.append(float(np.abs(ref - walk.com_ref[sel]).max()))
        state = plan.eval(sc.robot.step_time_s)
    return worst


def test_g1_skill_learned_from_the_scenario_replays_the_walk() -> None:
    """The G1 skill learned in Python from the scenario's [skill] (the Walker2 demonstrations
    by Remark 3) and its footholds reproduce `walk --open-loop`'s plans bit for bit."""
    sc = sg.Scenario.load(G1_PUSH)
    assert sc.robot.name == "g1" and sc.source_robot.name == "walker2"
    skill = sg.Skill.learn(
        sc.robot,
        demos=sc.demonstrations(),
        formulation=sc.formulation,
        source_robot=sc.source_robot,
        components=sc.components,
    )
    walk = sg.walk(G1_PUSH, open_loop=True)
    # The brake makes the plan of the first cycle after it the last one.
    starts = [p["start_s"] for p in walk.summary["plan_details"]]
    assert sc.brake_time_s is not None
    assert starts[-1] >= sc.brake_time_s and starts[-2] < sc.brake_time_s
    worst = replay_open_loop(sc, skill.planner(project_uncapturable_state=True), walk)
    assert len(worst) == len(starts) == 6
    # The first plan is the same to the bit; the later ones start from `Plan.eval(T)`,
    # which rounds differently from the walk's evaluation (measured 5-7e-9 m).
    assert worst[0] == 0.0
    assert max(worst) < 1e-7


def test_baseline_generator_replays_the_walk() -> None:
    sc = sg.Scenario.load("coman-push")
    gen = sg.Generator("vanilla_lmpc", sc.robot, formulation=sc.formulation)
    assert gen.name == "vanilla_lmpc" and gen.label.startswith("vanilla LMPC")
    walk = sg.walk("coman-push", open_loop=True, generator="vanilla_lmpc")
    worst = replay_open_loop(sc, gen, walk)
    assert len(worst) == len(walk.summary["plan_details"]) and max(worst) < 1e-7


def test_trajectory_physics_and_bounds(walker2: sg.Robot) -> None:
    fh = sg.Footholds.for_task("task2", walker2)
    tr = sg.Generator("lqr_dcm", walker2).plan(fh)
    assert tr.duration == pytest.approx(2 * walker2.step_time_s)
    s = tr.sample()
    n = len(s["t"])
    assert s["eta"].shape == (n, 9) and s["dcm_lo"].shape == (n, 2)
    c, dc, ddc = s["com"], s["com_vel"], s["com_acc"]
    omega = np.sqrt((walker2.gravity_mps2 + ddc[:, 2]) / (c[:, 2] - s["support_z"]))
    assert np.allclose(s["omega"], omega, atol=1e-12)
    assert np.allclose(s["dcm"], c[:, :2] + dc[:, :2] / omega[:, None], atol=1e-12)
    g = walker2.gravity_mps2 + ddc[:, 2]
    cop = c[:, :2] - ddc[:, :2] * (c[:, 2:3] - s["support_z"][:, None]) / g[:, None]
    assert np.allclose(s["cop"], cop, atol=1e-9)
    assert np.all(s["dcm_lo"] <= s["dcm_hi"])
    for k in (0, n // 3, n - 1):
        tk = float(s["t"][k])
        assert np.allclose(tr.eval(tk), s["eta"][k], atol=1e-12)
        assert tr.phase(tk) == s["phase"][k]
        (xl, xh), (yl, yh) = tr.dcm_bounds(tk)
        assert [xl, yl] == list(s["dcm_lo"][k]) and [xh, yh] == list(s["dcm_hi"][k])
        assert tr.support_z(tk) == s["support_z"][k]
    assert set(s["phase"]) == {"ds1", "ss1", "ds2", "ss2"}
    r = tr.report
    assert r["generator"] == "lqr_dcm" and r["outcome"] == tr.outcome == "planned"
    assert r["verified"] == tr.verified and "violation_max_dense" in r and "stats" in r
    assert tr.footholds.support == fh.support
    # The same footholds and state give the same trajectory (no hidden state).
    again = sg.Generator("lqr_dcm", walker2).plan(fh)
    assert np.array_equal(again.sample()["eta"], s["eta"])


def test_generator_errors(walker2: sg.Robot) -> None:
    assert set(sg.BASELINES) == {"vanilla_lmpc", "lmpc_safe", "nmpc_sqp", "lqr_dcm"}
    with pytest.raises(sg.InputError) as e:
        sg.Generator("lc_kmp", walker2)
    assert e.value.field == "method"
    with pytest.raises(sg.InputError) as e:
        sg.Generator("mpc", walker2)
    assert e.value.field == "generator"
    with pytest.raises(sg.InputError) as e:
        sg.Generator("lqr_dcm", walker2, formulation="other")
    assert e.value.field == "formulation"
    gen = sg.Generator("vanilla_lmpc", walker2)
    with pytest.raises(sg.InputError):
        gen.plan([0, 0.1, 0], [0.25, -0.1, 0], [2.0, 0.1, 0])  # 1.75 m step: out of reach
    with pytest.raises(sg.InputError) as e:
        gen.plan([0, 0.1, 0], [0.25, -0.1, 0], [0.5, 0.1, 0], state=[0.0] * 8)
    assert e.value.field == "state"


def test_project_uncapturable_state_gives_the_closest_safe_plan(skill: sg.Skill) -> None:
    fh = ([0, 0.1, 0], [0.2, -0.1, 0], [0.4, 0.1, 0])
    nominal = skill.plan(*fh, support="right")
    pushed = nominal.eval(0.0)
    pushed[3] += 1.5  # a hard forward push: 1.5 m/s more
    with pytest.raises(sg.InfeasibleError):
        skill.planner().plan(*fh, support="right", state=pushed)
    with pytest.raises(sg.NotCapturableError) as e:
        skill.planner(project_uncapturable_state=True).plan(*fh, support="right", state=pushed)
    plan = e.value.plan
    assert plan.verified and e.value.error_m >= 0.0
    # error_m is the distance of the closest safe plan's start from the state; the plan
    # starts slower than the pushed state (its DCM moved back into the capture region).
    e0 = plan.eval(0.0)
    assert e.value.error_m == pytest.approx(float(np.linalg.norm(e0[:3] - pushed[:3])), abs=1e-9)
    assert e0[3] < pushed[3]
    assert any("velocity changed" in b for b in e.value.binding)
