"""Where the CoM plans come from.

`PlanSource` is the protocol the walk loop uses (`run.make_plan_source` picks one).

- `BindingsPlanSource` (the default): safegait's Python package. It reads the scenario
  through the package (`sg.Scenario`: footholds, sides, timing, CoM heights, start,
  pushes, brake), learns the robot's skill from the scenario's `[skill]` (the Walker2
  demonstrations, transferred by Remark 3) or builds a baseline (`sg.Generator`), and
  **replans every cycle from the G1's measured CoM state** [c, dc, ddc] at the cycle start
  (mid double support), as `safegait walk`'s receding horizon does for the point mass. A
  state the planner cannot keep gives the closest safe plan (`NotCapturableError.plan`),
  recorded as an event.
- `CliWalkPlanSource`: runs the CLI (`safegait walk SCENARIO --out DIR`) once and serves
  the **reference** CoM of the plans it executed around safegait's own VHIP simulation
  (its `replan` is a no-op).
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, Sequence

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
    extra: Sequence[str] = ()  # more arguments of `safegait walk` (--formulation, --generator)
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
            self.exit_code = run_cli_walk(
                self.scenario, self.out_dir, extra=self.extra, binary=self.binary
            )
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


# --- safegait's Python package -----------------------------------------------------------

PLAN_DT_S = 0.001  # the plans are sampled at the 1 kHz of the controller

# Learned skills and built baselines, shared by the walks of one process (a push sweep
# walks the same scenario many times): (scenario file, formulation, generator) -> planner.
_GENERATORS: dict[tuple[str, str, str], Any] = {}


def _import_safegait() -> Any:
    try:
        import safegait as sg
    except ImportError as e:  # pragma: no cover - an environment without the wheel
        raise ImportError(
            "the bindings plan source needs the compiled safegait package: "
            "pip install ./crates/safegait-py (or use --plan-source cli)"
        ) from e
    if not hasattr(sg, "Scenario"):  # pragma: no cover - an old wheel
        raise ImportError("the installed safegait wheel predates sg.Scenario: reinstall it")
    return sg


@dataclass
class CyclePlan:
    """One executed plan: cycle k on footholds k, k+1, k+2, started at `start_s`."""

    cycle: int
    start_s: float
    final: bool
    plan: Any  # sg.Plan (LC-KMP) or sg.Trajectory (a baseline)
    samples: dict[str, np.ndarray]
    outcome: str  # planned, not_capturable, fallback
    requested_state: np.ndarray | None
    plan_ms: float
    verified: bool
    error_m: float = 0.0  # not capturable: distance of the plan's start from the state (m)
    binding: list[str] = field(default_factory=list)  # not capturable: rows binding at t = 0


class BindingsPlanSource:
    """Plans made in this process by safegait's Python package, replanned at every cycle
    start from the measured state (see the module docstring).

    `generator`: `lc_kmp` (a skill learned from the scenario's `[skill]`) or a baseline of
    `sg.BASELINES` (`vanilla_lmpc`, ...). `formulation` replaces the scenario's (`safegait`,
    `paper`). `replan_from_measured=False` plans every cycle from the previous plan's
    state at T instead (open loop: the plans never see the robot). `vhip=True` also walks
    the scenario in safegait's own VHIP simulation (`sg.walk`) for comparison.
    `execute_unsafe=True` executes LC-KMP plans that fail safegait's check on the 1 ms grid
    (`UnsafePlanError.plan`, an unverified closest safe plan) instead of refusing them, to
    measure what such plans do on the whole body (a baseline's plans are executed
    verified or not, as `safegait walk` does); every such plan is recorded.

    Every cycle is first planned in open loop when the source is made (that fixes the
    contact timeline the swing feet follow, which the plans do not change); `replan`
    replaces cycle k's plan at its start. A replan that fails (no plan, or an unsafe one)
    is recorded and replaced by the plan from the previous plan's state at T, else by the
    cycle's open-loop plan.
    """

    def __init__(
        self,
        scenario: Path | str,
        formulation: str | None = None,
        generator: str = "lc_kmp",
        replan_from_measured: bool = True,
        vhip: bool = False,
        execute_unsafe: bool = False,
    ) -> None:
        sg = _import_safegait()
        self.execute_unsafe = execute_unsafe
        self._sg = sg
        self.scenario = Path(scenario)
        self.sc = sg.Scenario.load(str(self.scenario), formulation=formulation)
        self.generator = generator
        self.formulation = self.sc.formulation
        self.replan_from_measured = replan_from_measured
        self.robot = self.sc.robot
        self._fh = self.sc.footholds
        timings = {(f["step_time_s"], f["double_support_ratio"]) for f in self._fh[2:]}
        r = self.robot
        if timings != {(r.step_time_s, r.double_support_ratio)}:
            raise NotImplementedError(
                f"{self.scenario}: the bindings plan source walks one step timing, the "
                f"robot's (T = {r.step_time_s} s, ratio {r.double_support_ratio}); "
                f"this scenario has {sorted(timings)}"
            )
        self.step_time = float(r.step_time_s)
        self._planner = self._make_planner()
        starts = list(self.sc.cycle_starts)
        brake = self.sc.brake_time_s
        final = len(starts) - 1
        if brake is not None:
            final = next((k for k, s in enumerate(starts) if brake <= s + 1e-9), final)
        self._starts = starts[: final + 1]
        self._final = final
        self.events: list[dict[str, Any]] = []
        self.joins = {"position_m": 0.0, "velocity_mps": 0.0, "acceleration_mps2": 0.0}
        self.replans: list[dict[str, Any]] = []
        # Open-loop plans of every cycle: the contact timeline and the plans until replanned.
        self.plans: list[CyclePlan] = []
        state = self.sc.initial_state
        for k in range(final + 1):
            cp = self._plan(k, state)
            self.plans.append(cp)
            state = cp.plan.eval(self.step_time)
        self.nominal = list(self.plans)
        self._replanned: set[int] = set()
        pushes = [dict(p) for p in self.sc.pushes]
        self.walk: dict[str, Any] = {
            "scenario": self.sc.name,
            "formulation": self.formulation,
            "generator": generator,
            "pushes": pushes,
            "mass_kg": self.sc.mass_kg,
            "plans": len(self.plans),
        }
        if vhip:
            self.walk.update(self._vhip_walk())

    # --- planning -----------------------------------------------------------------------
    def _make_planner(self) -> Any:
        sg = self._sg
        key = (str(self.scenario.resolve()), self.formulation, self.generator)
        gen = _GENERATORS.get(key)
        if gen is None:
            if self.generator == "lc_kmp":
                skill = sg.Skill.learn(
                    self.robot,
                    demos=self.sc.demonstrations(),
                    formulation=self.formulation,
                    source_robot=self.sc.source_robot,
                    components=self.sc.components,
                )
                gen = skill
            else:
                gen = sg.Generator(self.generator, self.robot, formulation=self.formulation)
            _GENERATORS[key] = gen
        self.skill = gen if self.generator == "lc_kmp" else None
        if self.generator == "lc_kmp":
            # A pushed state is planned from the nearest capturable one (as `walk` plans).
            return gen.planner(project_uncapturable_state=True)
        return gen

    def _plan(self, k: int, state: np.ndarray | None) -> CyclePlan:
        """Cycle k from `state` (raises the package's errors when there is no plan)."""
        sg = self._sg
        a, b, c = self._fh[k], self._fh[k + 1], self._fh[k + 2]
        heights = [a["com_height_m"], b["com_height_m"], c["com_height_m"]]
        t0 = time.perf_counter()
        outcome = "planned"
        error_m = 0.0
        binding: list[str] = []
        try:
            plan = self._planner.plan(
                a["position"],
                b["position"],
                c["position"],
                support=b["side"],
                state=None if state is None else np.asarray(state, dtype=float),
                com_heights=heights,
            )
            if getattr(plan, "outcome", "planned") == "not_capturable":
                outcome, error_m = "not_capturable", float(plan.error_m or 0.0)
        except sg.NotCapturableError as e:
            plan, outcome, error_m, binding = e.plan, "not_capturable", float(e.error_m), e.binding
            if not plan.verified and not self.execute_unsafe:
                raise
        except sg.UnsafePlanError as e:
            if not self.execute_unsafe:
                raise
            plan, outcome = e.plan, "unsafe"
        ms = (time.perf_counter() - t0) * 1e3
        return CyclePlan(
            cycle=k,
            start_s=float(self.sc.cycle_starts[k]),
            final=k == self._final,
            plan=plan,
            samples=plan.sample(PLAN_DT_S),
            outcome=outcome,
            requested_state=None if state is None else np.asarray(state, dtype=float).copy(),
            plan_ms=ms,
            verified=bool(plan.verified),
            error_m=error_m,
            binding=list(binding),
        )

    def _vhip_walk(self) -> dict[str, Any]:
        """safegait's own closed-loop VHIP walk of the same scenario and generator."""
        try:
            r = self._sg.walk(
                str(self.scenario), formulation=self.formulation, generator=self.generator
            )
        except self._sg.SafegaitError as e:
            return {"vhip": {"error": f"{type(e).__name__}: {e}"}}
        s = r.summary
        keep = (
            "fell",
            "stopped",
            "final_speed_mps",
            "com_tracking_error_max_m",
            "cop_outside_support_max_m",
            "not_capturable",
            "steps",
            "duration_s",
            "stop_time_s",
        )
        return {"vhip": {k: s.get(k) for k in keep} | {"plans": s.get("plans")}}

    # --- PlanSource ---------------------------------------------------------------------
    def footholds(self) -> list[Foothold]:
        n = self._final + 3
        return [
            (float(f["position"][0]), float(f["position"][1]), float(f["position"][2]), f["side"])
            for f in self._fh[:n]
        ]

    def _cycle(self, t: float) -> int:
        k = 0
        while k + 1 < len(self._starts) and t >= self._starts[k + 1] - 1e-9:
            k += 1
        return k

    def _support(self, k: int, phase: str) -> tuple[dict[str, bool], dict[str, np.ndarray]]:
        """The plan's contact flags and foot positions in a phase of cycle k."""
        prev, cur, nxt = (np.array(self._fh[k + i]["position"], dtype=float) for i in range(3))
        s = self._fh[k + 1]["side"]
        o = "left" if s == "right" else "right"
        if phase == "ds1":
            return {s: True, o: True}, {s: cur, o: prev}
        if phase == "ss1":
            return {s: True, o: False}, {s: cur, o: prev}
        if phase == "ds2":
            return {s: True, o: True}, {s: cur, o: nxt}
        return {s: False, o: True}, {s: cur, o: nxt}  # ss2 and the hold after it

    def phase_at(self, t: float) -> tuple[int, str]:
        ref = self.reference(t)
        return ref.support.cycle, ref.support.phase

    def reference(self, t: float) -> Reference:
        k = self._cycle(t)
        cp = self.plans[k]
        smp = cp.samples
        n = len(smp["t"])
        tau = t - self._starts[k]
        i = min(max(int(round(tau / PLAN_DT_S)), 0), n - 1)
        hold = cp.final and tau > smp["t"][-1] + 0.5 * PLAN_DT_S
        phase = "hold" if hold else str(smp["phase"][i])
        contact, feet = self._support(k, "ss2" if hold else phase)
        com = smp["com"][i].copy()
        if hold:
            vel, acc = np.zeros(3), np.zeros(3)
            dcm_ref, cop = com[:2].copy(), com[:2].copy()
        else:
            vel, acc = smp["com_vel"][i].copy(), smp["com_acc"][i].copy()
            dcm_ref, cop = smp["dcm"][i].copy(), smp["cop"][i].copy()
        lo, hi = smp["dcm_lo"][i], smp["dcm_hi"][i]
        support = SupportInfo(
            cycle=k,
            phase=phase,
            contact=contact,
            feet=feet,
            support_z=float(smp["support_z"][i]),
            omega=float(smp["omega"][i]),
            cop_ref=cop,
            dcm_bounds=np.array([lo[0], hi[0], lo[1], hi[1]]),
        )
        return Reference(com, vel, acc, dcm_ref, support)

    def replan(self, t: float, measured_state9: np.ndarray) -> None:
        """At cycle k's start: plan cycle k from the measured state (closed loop), or keep
        the plan from the previous plan's state at T (`replan_from_measured=False`)."""
        k = next((j for j, s in enumerate(self._starts) if abs(s - t) < 0.5e-3), None)
        if k is None or k in self._replanned:
            return
        self._replanned.add(k)
        state = np.asarray(measured_state9, dtype=float).copy()
        if not self.replan_from_measured:
            self._record_join(self.plans[k], state, t)
            return
        try:
            cp = self._plan(k, state)
        except self._sg.SafegaitError as e:
            fallback = self.plans[k - 1].plan.eval(self.step_time) if k > 0 else None
            message = f"{type(e).__name__}: {e}; "
            try:
                cp = self._plan(k, fallback if fallback is not None else self.sc.initial_state)
                message += "planned from the previous plan's state at T instead"
            except self._sg.SafegaitError:
                cp = self.nominal[k]
                message += "the cycle's open-loop plan is executed instead"
            self.events.append({"cycle": k, "time_s": t, "kind": "failed", "message": message})
            cp.outcome = "fallback"
        self.plans[k] = cp
        self._record_join(cp, state, t)

    def _record_join(self, cp: CyclePlan, state: np.ndarray, t: float) -> None:
        """Cycle cp.cycle starts executing at t with the robot at `state`."""
        if not cp.verified:
            report = cp.plan.report
            worst = report.get("violation_worst")
            self.events.append(
                {
                    "cycle": cp.cycle,
                    "time_s": t,
                    "kind": "unverified",
                    "violation_max_dense": report.get("violation_max_dense"),
                    "cop_outside_support_max_m": report.get("cop_outside_support_max_m"),
                    "message": f"the executed plan ({self.generator}, {self.formulation}) "
                    "violates "
                    + (f"{worst}" if worst else "a row")
                    + f" on the 1 ms grid by {report.get('violation_max_dense', float('nan')):.3e}",
                }
            )
        if cp.outcome == "not_capturable":
            self.events.append(
                {
                    "cycle": cp.cycle,
                    "time_s": t,
                    "kind": "not_capturable",
                    "error_m": cp.error_m,
                    "message": "the state is not capturable as modelled: the closest safe "
                    f"plan starts {cp.error_m:.4f} m away; binding at t = 0: "
                    + ("; ".join(cp.binding) if cp.binding else "-"),
                }
            )
        e0 = cp.samples["eta"][0]
        gap = np.abs(e0 - state)
        j = self.joins
        j["position_m"] = max(j["position_m"], float(np.linalg.norm(e0[:3] - state[:3])))
        j["velocity_mps"] = max(j["velocity_mps"], float(np.linalg.norm(e0[3:6] - state[3:6])))
        j["acceleration_mps2"] = max(
            j["acceleration_mps2"], float(np.linalg.norm(e0[6:] - state[6:]))
        )
        self.replans.append(
            {
                "cycle": cp.cycle,
                "time_s": t,
                "outcome": cp.outcome,
                "from_measured": self.replan_from_measured,
                "verified": cp.verified,
                "plan_ms": cp.plan_ms,
                "state": state.tolist(),
                "plan_start_gap_max": float(gap.max()),
            }
        )

    @property
    def duration(self) -> float:
        return float(self._starts[-1] + self.plans[-1].samples["t"][-1])

    @property
    def cycle_starts(self) -> list[float]:
        return list(self._starts)

    def contact_flags(self) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
        """t, the plan's contact flag per foot and its foot position per tick (the phases
        of the open-loop plans; replanning keeps the timing)."""
        t = np.arange(int(round(self.duration / PLAN_DT_S)) + 1) * PLAN_DT_S
        flags = {s: np.zeros(len(t), dtype=bool) for s in ("left", "right")}
        feet = {s: np.zeros((len(t), 3)) for s in ("left", "right")}
        for i, ti in enumerate(t):
            k = self._cycle(float(ti))
            smp = self.nominal[k].samples
            j = min(int(round((ti - self._starts[k]) / PLAN_DT_S)), len(smp["t"]) - 1)
            contact, pos = self._support(k, str(smp["phase"][j]))
            for s in ("left", "right"):
                flags[s][i] = contact[s]
                feet[s][i] = pos[s]
        return t, flags, feet

    def summary(self) -> dict[str, Any]:
        """The replanning's own figures for walk.json."""
        ms = np.array([r["plan_ms"] for r in self.replans]) if self.replans else np.zeros(1)
        return {
            "generator": self.generator,
            "formulation": self.formulation,
            "replan_from_measured": self.replan_from_measured,
            "plans": len(self.plans),
            "executed_plans": len(self.replans),
            "replans": sum(1 for r in self.replans if r["from_measured"]),
            "not_capturable": sum(1 for e in self.events if e["kind"] == "not_capturable"),
            "failed_replans": sum(1 for e in self.events if e["kind"] == "failed"),
            "unverified_plans": sum(1 for r in self.replans if not r["verified"]),
            "plan_ms": {"median": float(np.median(ms)), "max": float(ms.max())},
            "joins": dict(self.joins),
            "events": list(self.events),
            "cycles": list(self.replans),
        }
