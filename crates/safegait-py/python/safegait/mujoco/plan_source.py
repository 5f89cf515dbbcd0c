"""Where the CoM plans come from.

`PlanSource` is the protocol the walk loop uses; swapping the source is one line in
`run.py` (`make_plan_source`). `CliWalkPlanSource` runs the existing CLI
(`safegait walk SCENARIO --out DIR`) once, reads `trajectory.csv`, `footsteps.csv` and
`walk.json`, and serves the **reference** CoM of the executed plans (`ref_c*`, not the
VHIP-simulated CoM). Its `replan` is a no-op: the plans were made in closed loop around
safegait's own VHIP simulation, not around the G1's measured state. A later
`BindingsPlanSource` (safegait's Python API) replans from the measured state at each
cycle start.
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, Sequence

import numpy as np
from scipy.signal import savgol_filter

from ..csvfiles import read_csv

Foothold = tuple[float, float, float, str]

REPO_ROOT = Path(__file__).resolve().parents[5]


@dataclass(frozen=True)
class SupportInfo:
    """The plan's support at one instant."""

    cycle: int
    phase: str  # ds1, ss1, ds2, ss2, hold
    contact: dict[str, bool]  # the plan's contact flag per foot
    feet: dict[str, np.ndarray]  # position of the current or last contact per foot
    support_z: float
    omega: float
    cop_ref: np.ndarray  # planned CoP (x, y)
    dcm_bounds: np.ndarray  # x_lo, x_hi, y_lo, y_hi (eqs. 19-22)


@dataclass(frozen=True)
class Reference:
    com: np.ndarray
    com_vel: np.ndarray
    com_acc: np.ndarray
    dcm: np.ndarray
    support: SupportInfo


class PlanSource(Protocol):
    """A source of safegait CoM plans for the whole-body walk."""

    def footholds(self) -> list[Foothold]:
        """Every foothold the walk uses: (x, y, z, side), world frame."""
        ...

    def phase_at(self, t: float) -> tuple[int, str]:
        """(cycle, phase) at time t (s from the start of the first plan)."""
        ...

    def reference(self, t: float) -> Reference:
        """The plan's CoM state, DCM and support at time t."""
        ...

    def replan(self, t: float, measured_state9: np.ndarray) -> None:
        """Called at each cycle start (mid double support) with [c, dc, ddc] measured."""
        ...

    @property
    def duration(self) -> float:
        """End of the last plan (s)."""
        ...

    @property
    def cycle_starts(self) -> list[float]:
        """Start time of every executed plan (s)."""
        ...


def safegait_binary() -> Path:
    env = os.environ.get("SAFEGAIT_BIN")
    if env:
        return Path(env)
    return REPO_ROOT / "target" / "release" / "safegait"


def resolve_scenario(name: str) -> Path:
    """A scenario path, or a name resolved to `scenarios/NAME.toml` / `scenarios/g1-NAME.toml`."""
    p = Path(name)
    if p.suffix == ".toml" and p.is_file():
        return p.resolve()
    for cand in (
        REPO_ROOT / "scenarios" / f"{name}.toml",
        REPO_ROOT / "scenarios" / f"g1-{name}.toml",
    ):
        if cand.is_file():
            return cand
    raise FileNotFoundError(f"scenario {name!r}: no file {name} nor scenarios/{name}.toml")


def run_cli_walk(
    scenario: Path, out_dir: Path, extra: Sequence[str] = (), binary: Path | None = None
) -> int:
    """`safegait walk SCENARIO --out DIR` (exit 0 stopped, 3 fell or did not stop)."""
    exe = binary or safegait_binary()
    if not exe.is_file():
        raise FileNotFoundError(
            f"{exe} not found: build it with `cargo build --release -p safegait-cli` "
            "or set SAFEGAIT_BIN"
        )
    proc = subprocess.run(
        [str(exe), "walk", str(scenario), "--out", str(out_dir), *extra],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode not in (0, 3):
        raise RuntimeError(
            f"safegait walk {scenario} failed ({proc.returncode}): {proc.stderr.strip()}"
        )
    return proc.returncode


def _derivatives(t: np.ndarray, x: np.ndarray, seg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration of x (N x 3) by Savitzky-Golay within each segment."""
    dt = float(t[1] - t[0])
    vel = np.zeros_like(x)
    acc = np.zeros_like(x)
    bounds = np.flatnonzero(np.diff(seg) != 0) + 1
    starts = np.concatenate([[0], bounds])
    ends = np.concatenate([bounds, [len(t)]])
    for a, b in zip(starts, ends):
        n = b - a
        if n < 9:
            continue
        win = min(41, n if n % 2 == 1 else n - 1)
        order = min(4, win - 2)
        vel[a:b] = savgol_filter(x[a:b], win, order, deriv=1, delta=dt, axis=0, mode="interp")
        acc[a:b] = savgol_filter(x[a:b], win, order, deriv=2, delta=dt, axis=0, mode="interp")
    return vel, acc


@dataclass
class CliWalkPlanSource:
    """Plans of `safegait walk` read from its output files (reference CoM served)."""

    scenario: Path
    out_dir: Path | None = None
    run: bool = True
    binary: Path | None = None
    exit_code: int = 0
    walk: dict = field(default_factory=dict)
    _tmp: tempfile.TemporaryDirectory | None = None

    def __post_init__(self) -> None:
        self.scenario = Path(self.scenario)
        if self.out_dir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="safegait-walk-")
            self.out_dir = Path(self._tmp.name)
            self.run = True
        self.out_dir = Path(self.out_dir)
        if self.run:
            self.exit_code = run_cli_walk(self.scenario, self.out_dir, binary=self.binary)
        self._load()

    def _load(self) -> None:
        assert self.out_dir is not None
        self.walk = json.loads((self.out_dir / "walk.json").read_text())
        table = read_csv(self.out_dir / "trajectory.csv")
        self.columns = list(table)
        self._data = {c: v.astype(np.float64) for c, v in table.items() if c != "phase"}
        self._phase = [str(p) for p in table["phase"]]
        self.t = self._data["t"]
        self.dt = float(self.t[1] - self.t[0])
        ref = np.stack([self._data[f"ref_c{a}"] for a in "xyz"], axis=1)
        self._ref_c = ref
        self._ref_v, self._ref_a = _derivatives(self.t, ref, self._data["cycle"])
        # Hold phase: the plan is at rest.
        hold = np.array([p == "hold" for p in self._phase])
        self._ref_v[hold] = 0.0
        self._ref_a[hold] = 0.0
        self._cycle_starts = [
            float(self.t[i])
            for i in range(len(self.t))
            if i == 0 or self._data["cycle"][i] != self._data["cycle"][i - 1]
        ]
        self._footholds: list[Foothold] = []
        steps = read_csv(self.out_dir / "footsteps.csv")
        for k in range(len(steps["x"])):
            if bool(steps["taken"][k]):
                p = (float(steps["x"][k]), float(steps["y"][k]), float(steps["z"][k]))
                self._footholds.append((*p, str(steps["side"][k])))

    # --- PlanSource -------------------------------------------------------------------
    def footholds(self) -> list[Foothold]:
        return list(self._footholds)

    def _index(self, t: float) -> int:
        i = int(round(t / self.dt))
        return min(max(i, 0), len(self.t) - 1)

    def phase_at(self, t: float) -> tuple[int, str]:
        i = self._index(t)
        return int(self._data["cycle"][i]), self._phase[i]

    def reference(self, t: float) -> Reference:
        i = self._index(t)
        d = self._data
        past_end = t > self.t[-1] + 0.5 * self.dt
        vel = np.zeros(3) if past_end else self._ref_v[i].copy()
        acc = np.zeros(3) if past_end else self._ref_a[i].copy()
        support = SupportInfo(
            cycle=int(d["cycle"][i]),
            phase="hold" if past_end else self._phase[i],
            contact={"left": d["left_contact"][i] > 0.5, "right": d["right_contact"][i] > 0.5},
            feet={
                s: np.array([d[f"{s}_x"][i], d[f"{s}_y"][i], d[f"{s}_z"][i]])
                for s in ("left", "right")
            },
            support_z=float(d["support_z"][i]),
            omega=float(d["omega"][i]),
            cop_ref=np.array([d["cop_ref_x"][i], d["cop_ref_y"][i]]),
            dcm_bounds=np.array(
                [d["dcm_x_lo"][i], d["dcm_x_hi"][i], d["dcm_y_lo"][i], d["dcm_y_hi"][i]]
            ),
        )
        dcm = np.array([d["dcm_ref_x"][i], d["dcm_ref_y"][i]])
        return Reference(self._ref_c[i].copy(), vel, acc, dcm, support)

    def replan(self, t: float, measured_state9: np.ndarray) -> None:
        return None  # the CLI's plans are fixed: made around safegait's VHIP

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    @property
    def cycle_starts(self) -> list[float]:
        return list(self._cycle_starts)

    def contact_flags(self) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
        """t, the plan's contact flag per foot and its foot position per tick."""
        d = self._data
        flags = {s: d[f"{s}_contact"] > 0.5 for s in ("left", "right")}
        feet = {s: np.stack([d[f"{s}_{a}"] for a in "xyz"], axis=1) for s in ("left", "right")}
        return self.t, flags, feet

    def vhip_column(self, name: str) -> np.ndarray:
        return self._data[name]
