"""A plan from Python equals the CLI's: its JSON report, and plan.csv to the last digit."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import safegait as sg
from conftest import REPO, assert_same, cli_json, run_cli

ETA = ["cx", "cy", "cz", "dcx", "dcy", "dcz", "ddcx", "ddcy", "ddcz"]


def read_plan_csv(path: Path) -> dict[str, list[str]]:
    # The printed strings, for comparing characters (the units line skipped).
    with path.open(newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    assert rows, path
    return {k: [r[k] for r in rows] for k in rows[0]}


def cli_plan(cli: Path, out: Path, *args: str) -> tuple[dict, dict[str, list[str]]]:
    report = cli_json(cli, "plan", *args, "--json", "--out", str(out), "--no-plots")
    # The file written beside it is the same object.
    assert json.loads((out / "report.json").read_text()) == report
    return report, read_plan_csv(out / "plan.csv")


def check_samples_equal_csv(plan: sg.Plan, table: dict[str, list[str]]) -> None:
    s = plan.sample()
    n = len(table["t"])
    assert s["t"].shape == (n,)
    cols = {"t": s["t"]}
    for i, c in enumerate(ETA):
        cols[c] = s["eta"][:, i]
    cols["dcm_x"], cols["dcm_y"] = s["dcm"][:, 0], s["dcm"][:, 1]
    cols["cop_x"], cols["cop_y"] = s["cop"][:, 0], s["cop"][:, 1]
    for name, values in cols.items():
        digits = 3 if name == "t" else 9
        printed = np.array([float(v) for v in table[name]])
        # plan.csv rounds to `digits` decimals: the values agree to half its last digit
        # (and 1e-12 of arithmetic) and print to the same characters.
        assert np.max(np.abs(values - printed)) <= 0.5 * 10.0**-digits + 1e-12, name
        ours = [f"{v:.{digits}f}" for v in values]
        assert ours == table[name], name
    assert list(s["phase"]) == table["phase"]


@pytest.mark.parametrize("task", ["task1", "task2"])
def test_task_plan_equals_cli(cli: Path, skill: sg.Skill, tmp_path: Path, task: str) -> None:
    report, table = cli_plan(cli, tmp_path, "--task", task)
    plan = skill.planner().plan(task=task)  # a fresh planner: cold, as the CLI
    assert plan.task == task
    ours = plan.report
    assert_same(report, ours)
    assert report["verified"] is True and ours["task"] == task
    assert set(ours["timing_ms"]) == {"learn", "plan", "stages"}
    check_samples_equal_csv(plan, table)
    # The same footholds given as arrays plan the same trajectory (no task in the report).
    f = sg.Footholds.for_task(task, skill.robot)
    plan2 = skill.planner().plan(f.previous, f.current, f.next, support="right")
    assert plan2.task is None and plan2.report["task"] is None
    np.testing.assert_array_equal(plan2.sample()["eta"], plan.sample()["eta"])


@pytest.mark.parametrize("support", ["right", "left"])
def test_footholds_file_plan_equals_cli(
    cli: Path, skill: sg.Skill, tmp_path: Path, support: str
) -> None:
    sign = 1.0 if support == "right" else -1.0
    prev, cur, nxt = [0.02, 0.1 * sign, 0.0], [0.2, -0.1 * sign, 0.03], [0.38, 0.11 * sign, 0.0]
    text = f'previous = {prev}\ncurrent = {cur}\nnext = {nxt}\nsupport = "{support}"\n'
    path = tmp_path / "f.toml"
    path.write_text(text)
    report, table = cli_plan(cli, tmp_path / "out", "--footholds", str(path))
    plan = skill.planner().plan(prev, cur, nxt, support=support)
    assert_same(report, plan.report)
    assert plan.report["footholds"]["support"] == support
    check_samples_equal_csv(plan, table)
    plan3 = skill.planner().plan(sg.Footholds.from_file(path))
    np.testing.assert_array_equal(plan3.sample()["eta"], plan.sample()["eta"])


def test_unsafe_plan_carries_the_clis_report(cli: Path, walker2: sg.Robot) -> None:
    """The paper's formulation as written violates rows between its grid times: the CLI
    exits 3; Python raises UnsafePlanError with the same report and the plan."""
    report = cli_json(cli, "plan", "--task", "task2", "--formulation", "paper", "--json", ok=(3,))
    paper = sg.Skill.learn(walker2, formulation="paper")
    with pytest.raises(sg.UnsafePlanError) as info:
        paper.planner().plan(task="task2")
    e = info.value
    assert isinstance(e, sg.SafegaitError)
    assert e.report["verified"] is False
    assert_same(report, e.report)
    assert isinstance(e.plan, sg.Plan) and e.plan.verified is False
    assert_same(report, e.plan.report)
    assert report["violation_worst"] in str(e)


def test_cli_binary_is_this_checkout(cli: Path) -> None:
    """Guard: the reference binary reads the same shipped robot as the package."""
    out = run_cli(cli, "plan", "--task", "task1", "--json").stdout
    assert json.loads(out)["robot"] == "walker2"
    assert (REPO / "robots" / "walker2.toml").is_file()
