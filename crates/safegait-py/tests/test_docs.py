"""The documentation runs: the package docstring's example and the README's code."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import safegait as sg

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_package_docstring_example() -> None:
    result = doctest.testmod(sg, verbose=False)
    assert result.attempted >= 5 and result.failed == 0


def test_readme_code_runs() -> None:
    blocks = python_blocks(README.read_text())
    assert len(blocks) >= 4
    scope: dict = {}
    exec(blocks[0], scope)  # the "Use" section, as written
    assert scope["plan"].verified and scope["plan"].footholds.support == "left"
    # The demonstrations block, with `files` bound to the shipped CSV files.
    data = Path(__file__).resolve().parents[3] / "data" / "walker2"
    scope["files"] = sorted(data.glob("demo_*.csv"))
    exec(blocks[1], scope)
    assert scope["skill"].robot.name == "coman"
    exec(blocks[2], scope)
    assert scope["result"].summary["stopped"] is True
    exec(blocks[3], scope)  # a scenario walked with your own simulator: one replan
    assert scope["plan"].duration == 2 * scope["sc"].robot.step_time_s
