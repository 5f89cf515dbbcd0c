"""Demonstrations given as NumPy arrays learn the same skill as the same data in CSV files."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import safegait as sg
from conftest import REPO, assert_same

DATA = REPO / "data" / "walker2"


def load_csvs(directory: Path) -> list[np.ndarray]:
    """The shipped CSV files, read by NumPy (not by safegait)."""
    files = sorted(directory.glob("demo_*.csv"))
    assert len(files) == 4
    arrays = [np.loadtxt(f, delimiter=",", comments="#", skiprows=3) for f in files]
    for a in arrays:
        assert a.shape[1] == 10 and a.shape[0] > 100
    return arrays


def same_plans(a: sg.Skill, b: sg.Skill) -> None:
    """Two skills are the same if they plan the same trajectories, bit for bit."""
    for task in ("task2", "task1"):
        pa, pb = a.planner().plan(task=task), b.planner().plan(task=task)
        np.testing.assert_array_equal(pa.sample()["eta"], pb.sample()["eta"])
        assert_same(pa.report, pb.report, tol=0.0)
    # A replan from a perturbed current state (the task 1 plan's start, 1 cm/s faster).
    state = pa.eval(0.0) + np.array([0, 0, 0, 0.01, 0.005, 0, 0, 0, 0])
    f = sg.Footholds.for_task("task1", a.robot)
    pa = a.planner().plan(f, state=state)
    pb = b.planner().plan(f, state=state)
    np.testing.assert_array_equal(pa.sample()["eta"], pb.sample()["eta"])


@pytest.fixture(scope="module")
def arrays() -> list[np.ndarray]:
    return load_csvs(DATA)


def test_full_state_arrays_equal_the_shipped_csv_files(
    skill: sg.Skill, walker2: sg.Robot, arrays: list[np.ndarray]
) -> None:
    from_arrays = sg.Skill.learn(walker2, demos=arrays)
    assert from_arrays.demonstrations == 4
    same_plans(skill, from_arrays)
    # Lists of lists and tuples are array-likes too.
    as_lists = sg.Skill.learn(walker2, demos=tuple(a.tolist() for a in arrays))
    same_plans(skill, as_lists)
    # The directory itself, and its path as a str.
    same_plans(skill, sg.Skill.learn(walker2, demos=DATA))
    same_plans(skill, sg.Skill.learn("walker2", demos=str(DATA)))


def write_positions_set(directory: Path, arrays: list[np.ndarray]) -> list[np.ndarray]:
    """A positions-only copy of the set (t, cx, cy, cz) as CSV files with a manifest."""
    directory.mkdir()
    shutil.copy(DATA / "manifest.toml", directory / "manifest.toml")
    out = []
    for i, a in enumerate(arrays, start=1):
        p = a[:, :4]
        lines = ["t,cx,cy,cz"] + [",".join(f"{v:.9f}" for v in row) for row in p]
        (directory / f"demo_{i}.csv").write_text("\n".join(lines) + "\n")
        out.append(np.array([[float(f"{v:.9f}") for v in row] for row in p]))
    return out


def test_positions_only_arrays_equal_positions_only_files(
    tmp_path: Path, walker2: sg.Robot, arrays: list[np.ndarray], skill: sg.Skill
) -> None:
    positions = write_positions_set(tmp_path / "pos", arrays)
    from_files = sg.Skill.learn(walker2, demos=tmp_path / "pos")
    from_arrays = sg.Skill.learn(walker2, demos=positions)
    same_plans(from_files, from_arrays)
    # Estimated derivatives are not the shipped ones: the skill differs from the full-state one.
    a = from_arrays.planner().plan(task="task2").sample()["eta"]
    b = skill.planner().plan(task="task2").sample()["eta"]
    assert np.max(np.abs(a - b)) > 1e-9


def test_estimated_derivatives_are_those_of_a_quadratic(walker2: sg.Robot) -> None:
    """Positions of a quadratic in time (irregular sampling): the estimated velocity and
    acceleration are exact, so the skill equals the one learned from the full state."""
    rng = np.random.default_rng(3)
    demos_pos, demos_full = [], []
    T2 = 2 * walker2.step_time_s
    for k in range(3):
        t = np.sort(np.concatenate([[0.0, T2], rng.uniform(0.0, T2, 120)]))
        a = np.array([0.1, -0.05, 0.02]) * (1 + 0.1 * k)
        v0 = np.array([0.2, 0.05, 0.0])
        c0 = np.array([-0.05, 0.1, 0.61])
        c = c0 + np.outer(t, v0) + 0.5 * np.outer(t**2, a)
        dc = v0 + np.outer(t, a)
        ddc = np.tile(a, (len(t), 1))
        demos_pos.append(np.column_stack([t, c]))
        demos_full.append(np.column_stack([t, c, dc, ddc]))
    s_pos = sg.Skill.learn(walker2, demos=demos_pos, components=2)
    s_full = sg.Skill.learn(walker2, demos=demos_full, components=2)
    ref_pos, ref_full = s_pos.reference(), s_full.reference()
    np.testing.assert_allclose(ref_pos["mean"], ref_full["mean"], atol=1e-8)


def test_transfer_with_a_source_robot(arrays: list[np.ndarray]) -> None:
    """Walker2's arrays learned for COMAN with source_robot="walker2" (Remark 3) give the
    skill the shipped set gives COMAN (which names walker2 as its robot)."""
    coman = sg.Robot.load("coman")
    shipped = sg.Skill.learn(coman)
    walker2 = sg.Robot.load("walker2")
    from_arrays = sg.Skill.learn(coman, demos=arrays, source_robot=walker2)
    same_plans(shipped, from_arrays)
    assert from_arrays.robot == coman
