"""Shared fixtures of the Python tests.

The tests import the package from its source (``crates/safegait-py/python``, first on
``sys.path``, as the MuJoCo tests do) with the compiled ``_core`` of the installed wheel
(``pip install ./crates/safegait-py``; see ``safegait/__init__.py``). The reference data
come from elsewhere: the ``safegait`` command-line tool (``target/release/safegait``, or
``SAFEGAIT_BIN``), the shipped files under ``data/``, ``robots/`` and ``scenarios/``, and
formulas recomputed here with NumPy.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

PY = Path(__file__).resolve().parents[1] / "python"
if str(PY) not in sys.path:
    sys.path.insert(0, str(PY))

import safegait as sg  # noqa: E402

REPO = Path(__file__).resolve().parents[3]


def cli_path() -> Path:
    env = os.environ.get("SAFEGAIT_BIN")
    return Path(env) if env else REPO / "target" / "release" / "safegait"


@pytest.fixture(scope="session")
def cli() -> Path:
    """The CLI binary. Without it the tests that compare against it are skipped, unless
    its path was given (SAFEGAIT_BIN, as scripts/test does) or this is CI: then they fail."""
    exe = cli_path()
    if not exe.is_file():
        msg = f"{exe} not built (cargo build --release -p safegait-cli, or set SAFEGAIT_BIN)"
        if os.environ.get("CI") or os.environ.get("SAFEGAIT_BIN"):
            pytest.fail(msg)
        pytest.skip(msg)
    return exe


def run_cli(exe: Path, *args: str, ok: tuple[int, ...] = (0,)) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run([str(exe), *args], capture_output=True, text=True, cwd=REPO, timeout=600)
    assert proc.returncode in ok, f"safegait {' '.join(args)}: {proc.returncode}\n{proc.stderr}"
    return proc


def cli_json(exe: Path, *args: str, ok: tuple[int, ...] = (0,)) -> Any:
    return json.loads(run_cli(exe, *args, ok=ok).stdout)


@pytest.fixture(scope="session")
def walker2() -> sg.Robot:
    return sg.Robot.load("walker2")


@pytest.fixture(scope="session")
def skill(walker2: sg.Robot) -> sg.Skill:
    """The default skill: Walker2, the shipped demonstrations, the default formulation."""
    return sg.Skill.learn(walker2)


# Keys whose values are wall-clock measurements (they differ between any two runs).
TIMING_KEYS = {"timing_ms", "plan_ms", "learn_ms", "median_ms", "ms"}


def assert_same(a: Any, b: Any, tol: float = 1e-12, path: str = "", skip=TIMING_KEYS) -> None:
    """``a`` and ``b`` have the same structure, keys (in the same order), strings and
    integers, and floats within ``tol``; keys in ``skip`` are not compared."""
    if isinstance(a, dict):
        assert isinstance(b, dict), f"{path}: dict vs {type(b).__name__}"
        assert list(a.keys()) == list(b.keys()), f"{path}: keys {list(a)} vs {list(b)}"
        for k in a:
            if k in skip:
                continue
            assert_same(a[k], b[k], tol, f"{path}.{k}", skip)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: {a!r} vs {b!r}"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, tol, f"{path}[{i}]", skip)
    elif isinstance(a, bool) or a is None or isinstance(a, str):
        assert a == b, f"{path}: {a!r} vs {b!r}"
    elif isinstance(a, int):
        assert type(b) is int and a == b, f"{path}: {a!r} vs {b!r}"
    elif isinstance(a, float):
        assert type(b) is float, f"{path}: {a!r} vs {b!r}"
        assert abs(a - b) <= tol, f"{path}: {a!r} vs {b!r}"
    else:
        raise AssertionError(f"{path}: unexpected type {type(a).__name__}")


def pytest_terminal_summary(terminalreporter: Any) -> None:
    """Measurements tests report with `record_property("measured", text)` (e.g. the G1
    controller's time per 1 kHz tick), printed after the run, also without `-s`."""
    lines = []
    for reports in terminalreporter.stats.values():
        for r in reports:
            for key, value in getattr(r, "user_properties", []):
                if key == "measured" and getattr(r, "when", "") == "call":
                    lines.append(f"{r.nodeid.split('::')[-1]}: {value}")
    if lines:
        terminalreporter.write_sep("-", "measured")
        for line in lines:
            terminalreporter.write_line(line)
