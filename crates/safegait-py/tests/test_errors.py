"""Every error is an exception with typed fields, located where the input is wrong."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import safegait as sg
from conftest import REPO, cli_path, run_cli

ROBOT_TEXT = (REPO / "robots" / "walker2.toml").read_text()


def line_of(text: str, start: str) -> int:
    """1-based line of the first line of ``text`` that starts with ``start``."""
    for i, line in enumerate(text.splitlines(), start=1):
        if line.strip().startswith(start):
            return i
    raise AssertionError(start)


def test_every_exception_is_a_safegait_error() -> None:
    for e in (
        sg.InputError,
        sg.InfeasibleError,
        sg.UnsafePlanError,
        sg.NotCapturableError,
        sg.LearnError,
        sg.SolverError,
    ):
        assert issubclass(e, sg.SafegaitError) and issubclass(e, Exception)


def test_bad_robot_file(tmp_path: Path) -> None:
    assert "x_max_m = 0.15" in ROBOT_TEXT
    text = ROBOT_TEXT.replace("x_max_m = 0.15", "x_max_m = -0.2")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    for load in (sg.Robot.from_file, sg.Robot.load):
        with pytest.raises(sg.InputError) as info:
            load(path)
        e = info.value
        assert e.file == str(path)
        assert e.line == line_of(text, "x_max_m")
        assert e.field == "foot.x_max_m"
        assert "x_min_m" in e.message and str(e).startswith(f"{path}:{e.line}:")
    # The CLI refuses the same file with the same location.
    if cli_path().is_file():
        out = run_cli(cli_path(), "plan", "--robot", str(path), ok=(2,))
        assert f"{path}:{line_of(text, 'x_max_m')}:" in out.stderr
    # An unknown key, and an unknown name.
    path.write_text(ROBOT_TEXT.replace("[foot]", "[foot]\nheel_m = 0.1"))
    with pytest.raises(sg.InputError) as info:
        sg.Robot.from_file(path)
    assert info.value.line == line_of(path.read_text(), "heel_m")
    with pytest.raises(sg.InputError) as info:
        sg.Robot.load("no-such-robot")
    assert info.value.field == "robot" and info.value.file is None


def test_too_few_demonstrations(tmp_path: Path, walker2: sg.Robot) -> None:
    data = REPO / "data" / "walker2"
    one = np.loadtxt(data / "demo_1.csv", delimiter=",", comments="#", skiprows=3)
    with pytest.raises(sg.InputError) as info:
        sg.Skill.learn(walker2, demos=[one])
    assert info.value.field == "demos" and "at least 2" in info.value.message
    with pytest.raises(sg.InputError):
        sg.Skill.learn(walker2, demos=[])
    # A manifest listing one file: the error names the manifest, the line and the key.
    d = tmp_path / "one"
    d.mkdir()
    text = (data / "manifest.toml").read_text()
    start = text.index("files = [")
    end = text.index("]", start) + 1
    text = text[:start] + 'files = ["demo_1.csv"]' + text[end:]
    (d / "manifest.toml").write_text(text)
    (d / "demo_1.csv").write_text((data / "demo_1.csv").read_text())
    with pytest.raises(sg.InputError) as info:
        sg.Skill.learn(walker2, demos=d)
    e = info.value
    assert e.file == str(d / "manifest.toml")
    assert e.line == line_of(text, "files")
    assert e.field == "files"


def test_malformed_demonstration_arrays(walker2: sg.Robot) -> None:
    data = REPO / "data" / "walker2"
    a = np.loadtxt(data / "demo_1.csv", delimiter=",", comments="#", skiprows=3)
    b = np.loadtxt(data / "demo_2.csv", delimiter=",", comments="#", skiprows=3)
    with pytest.raises(sg.InputError) as info:
        sg.Skill.learn(walker2, demos=[a, b[:, :7]])
    assert info.value.field == "demos[1]" and "(n, 10)" in str(info.value)
    bad = b.copy()
    bad[20, 0] = bad[19, 0]
    with pytest.raises(sg.InputError) as info:
        sg.Skill.learn(walker2, demos=[a, bad])
    assert info.value.field == "demos[1].t" and info.value.line == 21
    bad = b.copy()
    bad[5, 3] = np.nan
    with pytest.raises(sg.InputError) as info:
        sg.Skill.learn(walker2, demos=[a, bad])
    assert info.value.field == "demos[1].cz" and info.value.line == 6
    with pytest.raises(sg.InputError) as info:
        sg.Skill.learn(walker2, demos=[a, b[:5]])
    assert info.value.field == "demos[1]"
    # A cycle that does not cover [0, 2T].
    with pytest.raises(sg.InputError):
        sg.Skill.learn(walker2, demos=[a, b[: len(b) // 2]])
    with pytest.raises(sg.InputError) as info:
        sg.Skill.learn(walker2, demos=[a, "not an array"])
    assert info.value.field == "demos[1]"
    with pytest.raises(sg.InputError) as info:
        sg.Skill.learn(walker2, formulation="nope")
    assert info.value.field == "formulation"


def test_step_beyond_reach(skill: sg.Skill) -> None:
    robot = skill.robot
    f = sg.Footholds.for_task("task1", robot)
    nxt = f.current + np.array([robot.step_length_m[1] + 0.05, 0.2, 0.0])
    with pytest.raises(sg.InfeasibleError) as info:
        skill.planner().plan(f.previous, f.current, nxt)
    e = info.value
    assert e.step == "second" and e.phase == "ds2"
    # The step onto `next` lands at T - T_d/2.
    assert e.t_s == pytest.approx(robot.step_time_s - robot.double_support_time_s / 2, abs=1e-12)
    assert e.family == "step-length" and e.field == "next" and e.source == "phase_one"
    assert e.binding == [e.constraint] + e.conflicting and "next" in e.constraint
    # A rise beyond the robot's limit, on the first step.
    cur = f.current + np.array([0.0, 0.0, robot.max_step_rise_m + 0.05])
    with pytest.raises(sg.InfeasibleError) as info:
        skill.planner().plan(f.previous, cur, f.next)
    e = info.value
    assert (e.step, e.phase, e.t_s, e.family, e.field) == (
        "first",
        "ds1",
        0.0,
        "step-rise",
        "current",
    )


def test_infeasible_request(skill: sg.Skill) -> None:
    """A state whose DCM is far outside the capture region at t = 0 cannot start a plan."""
    plan = skill.planner().plan(task="task1")
    state = plan.eval(0.0)
    state[4] += 2.0  # 2 m/s more lateral velocity: the DCM moves by ~0.5 m
    with pytest.raises(sg.InfeasibleError) as info:
        skill.planner().plan(task="task1", state=state)
    e = info.value
    assert (e.step, e.phase, e.t_s, e.family) == ("first", "ds1", 0.0, "dcm")
    assert e.field == "state"
    assert "/y/" in e.constraint and e.binding[0] == e.constraint


def test_malformed_plan_arguments(skill: sg.Skill) -> None:
    p = skill.planner()
    f = sg.Footholds.for_task("task1", skill.robot)
    cases: list[tuple[dict[str, Any], str]] = [
        (dict(previous=f.previous, current=[0.1, 0.2], next=f.next), "current"),
        (dict(previous=f.previous, current=f.current, next=[0, np.nan, 0]), "next"),
        (dict(previous="abc", current=f.current, next=f.next), "previous"),
        (dict(previous=f.previous, current=f.current), "next"),
        (dict(previous=f.previous, current=f.current, next=f.next, support="up"), "support"),
        (dict(task="task1", state=np.zeros(8)), "state"),
        (dict(task="task9"), "task"),
        (dict(task="task1", com_heights=[0.6, 0.6, 5.0]), "com_heights"),
    ]
    for kwargs, field in cases:
        with pytest.raises(sg.InputError) as info:
            p.plan(**kwargs)
        assert info.value.field == field, (kwargs, str(info.value))
    plan = p.plan(task="task1")
    with pytest.raises(sg.InputError) as info:
        plan.sample(dt=0.0)
    assert info.value.field == "dt"
    with pytest.raises(sg.InputError) as info:
        sg.walk("no-such-scenario")
    assert info.value.field == "scenario"
