"""safegait: safe two-step centre-of-mass plans for humanoid walking.

Learn a walking skill from a few demonstrations once, then plan two steps at a time: three
footholds in, a CoM trajectory out that keeps the robot able to stop on the next foot
(linearised 3-D capturability on a linearly constrained kernelized movement primitive,
LC-KMP), every constraint checked on a 1 ms grid. Units: metres, seconds, radians; world
frame x forward, y left, z up.

    >>> import safegait as sg
    >>> robot = sg.Robot.load("walker2")
    >>> skill = sg.Skill.learn(robot)          # the shipped Walker2 demonstrations
    >>> planner = skill.planner()              # warm-starts consecutive replans
    >>> plan = planner.plan([0, 0.1, 0], [0.25, -0.1, 0.07], [0.45, 0.1, 0], support="right")
    >>> s = plan.sample()                      # dict of NumPy arrays at 1 kHz
    >>> s["com"].shape, s["dcm_lo"].shape
    ((1401, 3), (1401, 2))
    >>> plan.report["verified"]                # the dict of `safegait plan --json`
    True

Also: ``sg.walk("stairs")`` (a multi-step walk in the VHIP simulation, the dict of
``safegait walk --json`` and the 1 kHz trajectory) and ``sg.compare("task2")`` (LC-KMP
against the paper's baselines). ``sg.read_csv(path)`` reads any CSV file safegait writes
into a dict of NumPy arrays. Errors are exceptions with typed fields: ``InputError``
(``file``, ``line``, ``field``), ``InfeasibleError`` (``step``, ``phase``, ``t_s``,
``family``, ``binding``), ``UnsafePlanError`` (``plan``, ``report``), all ``SafegaitError``.
Learning, planning and walking release the GIL; a ``Skill`` may be shared between threads.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
from pathlib import Path


def _ensure_core() -> None:
    """Make ``safegait._core`` importable when this file is a source checkout.

    An installed package has its compiled ``_core`` beside this file. A source checkout
    put first on ``sys.path`` (``crates/safegait-py/python``, as the tests and the MuJoCo
    subpackage do) has none: it then uses the compiled module of the installed package
    (``pip install ./crates/safegait-py``), found further along ``sys.path``.
    """
    here = Path(__file__).resolve().parent
    suffixes = importlib.machinery.EXTENSION_SUFFIXES
    if "safegait._core" in sys.modules or any((here / f"_core{s}").is_file() for s in suffixes):
        return
    for entry in sys.path:
        pkg = Path(entry or ".") / "safegait"
        try:
            if not pkg.is_dir() or pkg.resolve() == here:
                continue
        except OSError:
            continue
        for s in suffixes:
            f = pkg / f"_core{s}"
            if not f.is_file():
                continue
            spec = importlib.util.spec_from_file_location("safegait._core", f)
            if spec is None or spec.loader is None:
                continue
            module = importlib.util.module_from_spec(spec)
            sys.modules["safegait._core"] = module
            spec.loader.exec_module(module)
            return


_ensure_core()

from ._core import (  # noqa: E402
    BUILTIN_ROBOTS,
    BUILTIN_SCENARIOS,
    TASKS,
    Footholds,
    InfeasibleError,
    InputError,
    LearnError,
    NotCapturableError,
    Plan,
    Planner,
    Robot,
    SafegaitError,
    Skill,
    SolverError,
    UnsafePlanError,
    WalkResult,
    __version__,
    compare,
    walk,
)
from .csvfiles import read_csv, read_units  # noqa: E402

__all__ = [
    "BUILTIN_ROBOTS",
    "BUILTIN_SCENARIOS",
    "TASKS",
    "Footholds",
    "InfeasibleError",
    "InputError",
    "LearnError",
    "NotCapturableError",
    "Plan",
    "Planner",
    "Robot",
    "SafegaitError",
    "Skill",
    "SolverError",
    "UnsafePlanError",
    "WalkResult",
    "__version__",
    "compare",
    "read_csv",
    "read_units",
    "walk",
]
