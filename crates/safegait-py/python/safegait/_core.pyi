"""Type stubs of ``safegait._core``, the compiled half of the package.

Units are in the names (``_m`` metres, ``_s`` seconds, ``_mps`` m/s, ``_mps2`` m/s^2,
``_per_s`` 1/s); world frame x forward, y left, z up. A state ``eta`` is
``[cx, cy, cz, dcx, dcy, dcz, ddcx, ddcy, ddcz]`` (m, m/s, m/s^2).
"""

from __future__ import annotations

import os
from typing import Any, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
BUILTIN_ROBOTS: list[str]
"""Names `Robot.load` knows without a file: ``walker2``, ``coman``."""
BUILTIN_SCENARIOS: list[str]
"""Names `walk` knows without a file: ``stone``, ``stairs``, ``stretch``, ``coman-*``."""
TASKS: list[str]
"""The paper's tasks: ``task1`` (flat, 0.15 m steps), ``task2`` (0.25 / 0.20 m, +/-0.07 m)."""
BASELINES: list[str]
"""The baselines `Generator` builds: ``vanilla_lmpc``, ``lmpc_safe``, ``nmpc_sqp``, ``lqr_dcm``."""

FloatArray = npt.NDArray[np.float64]
Vec3 = Union[Sequence[float], FloatArray]
"""An array-like of 3 numbers ``[x, y, z]`` (m)."""
State = Union[Sequence[float], FloatArray]
"""An array-like of 9 numbers ``[c, dc, ddc]`` (m, m/s, m/s^2)."""
Side = str
"""``"right"`` or ``"left"``."""
PathLike = Union[str, os.PathLike[str]]

class SafegaitError(Exception):
    """Base class of every error safegait raises."""

class InputError(SafegaitError):
    """A malformed, inconsistent or out-of-range input, located as precisely as possible."""

    file: Optional[str]
    """The file the value came from, or None."""
    line: Optional[int]
    """1-based line in that file (for an array of demonstrations: its 1-based row), or None."""
    field: Optional[str]
    """The TOML key (``foot.x_max_m``), CSV column, or argument (``next``, ``demos[1].t``)."""
    message: str
    """What is wrong and what was expected."""

class InfeasibleError(SafegaitError):
    """A request that cannot be planned, and where: the step, phase, time and family."""

    step: Literal["first", "second"]
    """``first``: standing on ``current``; ``second``: onto ``next`` and stopping there."""
    phase: Literal["ds1", "ss1", "ds2", "ss2"]
    """The phase of eq. (18)."""
    t_s: float
    """Time in the plan (s)."""
    family: str
    """``step-length``, ``step-width``, ``step-rise``, or a row family: ``dcm``, ``cop``,
    ``vertical``, ``omega``, ``friction``."""
    binding: list[str]
    """The constraint that cannot be met, then the rows that prevent it."""
    constraint: str
    """The constraint that cannot be met (a row label, or the step between two footholds)."""
    conflicting: list[str]
    """The rows that prevent it (from the QP's Farkas certificate; empty for phase one)."""
    field: Optional[str]
    """The request argument to change (``previous``, ``current``, ``next``, ``state``)."""
    reason: str
    """What is wrong and what would be needed."""
    source: Literal["phase_one", "certificate"]
    """A check of the request before solving, or the QP's certificate."""

class NotCapturableError(SafegaitError):
    """The given state cannot start a safe plan."""

    error_m: float
    """Distance between the state and the closest safe plan's start (m)."""
    binding: list[str]
    """The rows active at t = 0."""
    plan: Plan
    """The plan that was found (starting elsewhere)."""

class UnsafePlanError(SafegaitError):
    """The plan violates a safety constraint on the 1 ms grid (returned for inspection)."""

    plan: Plan
    """The plan, not verified."""
    report: dict[str, Any]
    """Its report, as ``safegait plan --json`` (``verified`` is False)."""

class LearnError(SafegaitError):
    """Learning a skill failed."""

    kind: Literal[
        "too_few_demonstrations",
        "too_few_samples",
        "non_finite",
        "not_positive_definite",
        "unusable",
    ]
    needed: Optional[int]
    got: Optional[int]

class SolverError(SafegaitError):
    """A QP solver failed (iteration limit, numerical breakdown)."""

class Robot:
    """A biped's parameters (paper Table I); every quantity carries its unit in its name.

    Intervals are ``(min, max)`` tuples; lateral bounds are for the right foot in support
    (the swing foot steps to +y).
    """

    @staticmethod
    def load(name_or_path: PathLike) -> Robot:
        """A built-in robot (``"walker2"``, ``"coman"``) or a robot TOML file.

        Raises:
            InputError: unknown name, malformed or inconsistent file (``file``, ``line``,
                ``field``).
        """
    @staticmethod
    def from_file(path: PathLike) -> Robot:
        """A robot TOML file. Raises `InputError` with its file, line and field."""
    @staticmethod
    def from_toml(text: str) -> Robot:
        """A robot from TOML text in the robot file format."""
    def to_toml(self) -> str:
        """The robot as TOML text in the robot file format."""
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str:
        """Where the numbers come from."""
    @property
    def gravity_mps2(self) -> float:
        """g (m/s^2)."""
    @property
    def friction_coefficient(self) -> float:
        """u of eq. (25)."""
    @property
    def step_time_s(self) -> float:
        """Step duration T (s); a plan lasts 2T."""
    @property
    def double_support_ratio(self) -> float:
        """T_d / T."""
    @property
    def double_support_time_s(self) -> float:
        """T_d (s)."""
    @property
    def nominal_com_height_m(self) -> float:
        """z_c above the support foothold (m)."""
    @property
    def nominal_step_length_m(self) -> float: ...
    @property
    def nominal_step_width_m(self) -> float: ...
    @property
    def step_length_m(self) -> Tuple[float, float]:
        """Step length bounds l_x (m)."""
    @property
    def step_width_right_m(self) -> Tuple[float, float]:
        """Step width bounds l_y for right support (m)."""
    @property
    def foot_x_m(self) -> Tuple[float, float]:
        """Sole rectangle r_x (m)."""
    @property
    def foot_y_right_m(self) -> Tuple[float, float]:
        """Sole rectangle r_y of the right foot (m)."""
    @property
    def omega_per_s(self) -> Tuple[float, float]:
        """Bounds on omega, eq. (10) (1/s)."""
    @property
    def height_m(self) -> Tuple[float, float]:
        """Bounds on c_z - d_z, eq. (23) (m)."""
    @property
    def max_step_rise_m(self) -> float:
        """Largest height difference between consecutive footholds (m)."""
    @property
    def omega0_per_s(self) -> float:
        """sqrt(g / z_c) (1/s)."""

class Footholds:
    """The three footholds of a plan (sole centres, world frame, m) and the support side.

    ``previous`` (d^{i-1}): where the swing foot lifts off; ``current`` (d^i): the support
    foot of the first step; ``next`` (d^{i+1}): where the swing foot lands and the robot must
    be able to stop. Each is ``[x, y, z]`` (heading 0) or ``[x, y, z, yaw]`` with the foot's
    heading in radians about z (0 = facing +x).
    """

    def __init__(
        self, previous: Vec3, current: Vec3, next: Vec3, support: Side = "right"
    ) -> None: ...
    @staticmethod
    def for_task(name: str, robot: Robot) -> Footholds:
        """One of the paper's tasks for ``robot``'s step width, right support."""
    @staticmethod
    def from_file(path: PathLike) -> Footholds:
        """A footholds TOML file (``previous``, ``current``, ``next``, ``support``)."""
    @property
    def previous(self) -> FloatArray:
        """d^{i-1} (m), shape (3,)."""
    @property
    def current(self) -> FloatArray:
        """d^i (m), shape (3,)."""
    @property
    def next(self) -> FloatArray:
        """d^{i+1} (m), shape (3,)."""
    @property
    def yaw(self) -> FloatArray:
        """Headings of previous, current and next (rad), shape (3,)."""
    @property
    def support(self) -> Side: ...
    @property
    def task(self) -> Optional[str]:
        """``task1`` / ``task2`` if made by `Footholds.for_task`, else None."""
    def mirrored(self) -> Footholds:
        """The footholds mirrored in y (support on the other foot)."""
    def to_toml(self) -> str: ...

class Skill:
    """A learned walking skill (GMM/GMR reference + LC-KMP basis, paper Section V).

    Immutable and shareable between threads; make planners with ``skill.planner()``.
    """

    @staticmethod
    def learn(
        robot: Union[Robot, PathLike],
        demos: Union[None, PathLike, Sequence[npt.ArrayLike]] = None,
        formulation: str = "safegait",
        source_robot: Union[None, Robot, PathLike] = None,
        components: int = 8,
    ) -> Skill:
        """Learn a walking skill for ``robot`` (releases the GIL while learning).

        Args:
            robot: a `Robot`, or a built-in name / robot file for `Robot.load`.
            demos: ``None`` (the shipped Walker2 set, scaled to ``robot``), a directory with
                ``manifest.toml`` and CSV files, or a list of array-likes of shape (n, 10)
                (``t, cx, cy, cz, dcx, dcy, dcz, ddcx, ddcy, ddcz``; s, m, m/s, m/s^2) or
                (n, 4) (``t, cx, cy, cz``; derivatives estimated as for a positions-only CSV
                file). Each is one two-step cycle t in [0, 2T] in the canonical frame (first
                support foothold at the origin, right foot in support first).
            formulation: ``"safegait"`` (default) or ``"paper"``.
            source_robot: the robot the demonstrations were recorded on (Remark 3 scales
                them to ``robot``). Default: the manifest's robot, or ``robot`` for arrays.
            components: GMM components.

        Raises:
            InputError: malformed file or array (``file``, ``line``, ``field``), too few
                demonstrations, unknown formulation.
            LearnError: data that cannot be learned.
        """
    def planner(self, *, project_uncapturable_state: bool = False) -> Planner:
        """A reusable, warm-starting planner sharing this skill (one per thread).

        Args:
            project_uncapturable_state: a ``state`` whose DCM is outside the capture region
                at t = 0 (a pushed robot) is refused (``InfeasibleError``) when False; when
                True (as ``safegait walk`` plans) it is moved to the nearest capturable state
                by a change of its CoM velocity, planned from, and ``NotCapturableError`` is
                raised with that closest safe plan as ``plan`` and ``error_m``.
        """
    def plan(
        self,
        previous: Union[None, Vec3, Footholds] = None,
        current: Optional[Vec3] = None,
        next: Optional[Vec3] = None,
        support: Side = "right",
        state: Optional[State] = None,
        *,
        task: Optional[str] = None,
        com_heights: Optional[Vec3] = None,
        state_at: Optional[Tuple[float, State]] = None,
    ) -> Plan:
        """One plan with a planner of its own (cold start); as `Planner.plan`."""
    @property
    def robot(self) -> Robot: ...
    @property
    def formulation(self) -> str: ...
    @property
    def demonstrations(self) -> int:
        """Number of demonstrations learned from."""
    @property
    def components(self) -> int: ...
    @property
    def learn_ms(self) -> float:
        """Time it took to learn (ms)."""
    @property
    def basis_rank(self) -> int: ...
    @property
    def memory_bytes(self) -> int: ...
    def reference(self) -> dict[str, FloatArray]:
        """The GMR reference (canonical frame): ``t`` (n,), ``mean`` (n, 9), ``cov`` (n, 9, 9)."""

class Planner:
    """A reusable planner: keeps buffers and warm-starts from the previous plan.

    Calls from several threads are serialised; give each thread its own planner.
    """

    def plan(
        self,
        previous: Union[None, Vec3, Footholds] = None,
        current: Optional[Vec3] = None,
        next: Optional[Vec3] = None,
        support: Side = "right",
        state: Optional[State] = None,
        *,
        task: Optional[str] = None,
        com_heights: Optional[Vec3] = None,
        state_at: Optional[Tuple[float, State]] = None,
    ) -> Plan:
        """Plan two steps (Sections IV-VI), verified on the 1 ms grid; releases the GIL.

        Args:
            previous, current, next: footholds d^{i-1}, d^i, d^{i+1} ([x, y, z] in m,
                world frame), or a `Footholds` as ``previous`` alone.
            support: the foot on ``current``: ``"right"`` or ``"left"``.
            state: the current state [c, dc, ddc] (m, m/s, m/s^2), or None.
            task: instead of footholds, ``"task1"`` or ``"task2"`` (the report names it).
            com_heights: nominal CoM height over previous, current, next (m).
            state_at: ``(t_s, state)``, a state measured inside the window's first step
                (0 < t_s < T): the plan passes through its position and velocity at t_s,
                with its rows kept and verified from t_s on (the part before is past);
                ``state`` is then only the first desired point.

        Raises:
            InputError: malformed arguments (``field`` names the argument).
            InfeasibleError: a step beyond reach, a state that is not capturable, rows that
                cannot all hold (``step``, ``phase``, ``t_s``, ``family``, ``binding``).
            UnsafePlanError: a row violated on the 1 ms grid (``plan``, ``report``).
        """
    def forget(self) -> None:
        """Forget the previous plan: the next plan starts cold."""
    @property
    def robot(self) -> Robot: ...

class Plan:
    """A verified two-step plan: eta(t) on [0, 2T] (world frame), DCM, CoP, bounds, report."""

    @property
    def report(self) -> dict[str, Any]:
        """The dict of ``safegait plan --json`` (a new dict on every access)."""
    @property
    def verified(self) -> bool: ...
    @property
    def duration(self) -> float:
        """2T (s)."""
    @property
    def footholds(self) -> Footholds: ...
    @property
    def task(self) -> Optional[str]:
        """``task1`` / ``task2`` if planned with ``task=`` or `Footholds.for_task`, else None."""
    def eval(self, t: float) -> FloatArray:
        """eta(t) = [c, dc, ddc] (m, m/s, m/s^2) at t (s, clamped to [0, 2T]), shape (9,)."""
    def phase(self, t: float) -> Literal["ds1", "ss1", "ds2", "ss2"]:
        """The phase at t (eq. 18)."""
    def dcm_bounds(self, t: float) -> Tuple[Tuple[float, float], Tuple[float, float]]:
        """The DCM capture region at t: ((x_lo, x_hi), (y_lo, y_hi)) (m, eqs. 19-22)."""
    def sample(self, dt: float = 0.001) -> dict[str, npt.NDArray[Any]]:
        """The plan every ``dt`` seconds over [0, 2T], both ends included.

        Keys (float64 unless said): ``t`` (n,) s; ``eta`` (n, 9); ``com`` (n, 3) m,
        ``com_vel`` (n, 3) m/s, ``com_acc`` (n, 3) m/s^2; ``dcm`` (n, 2) m (eq. 9 with the
        true omega of eq. 8); ``cop`` (n, 2) m (eq. 7); ``dcm_lo``, ``dcm_hi`` (n, 2) m, the
        DCM bounds per axis [x, y] (eqs. 19-22); ``phase`` (n,) str (``ds1`` ... ``ss2``);
        ``support_z`` (n,) m; ``omega`` (n,) 1/s. At 1 ms: the values of ``plan.csv``.
        """

class WalkResult:
    """A finished walk: ``summary`` and the 1 kHz trajectory (also as attributes)."""

    @property
    def summary(self) -> dict[str, Any]:
        """The dict of ``safegait walk --json`` (fell, stopped, final_speed_mps, steps, ...)."""
    @property
    def trajectory(self) -> dict[str, npt.NDArray[Any]]:
        """Every 1 ms tick (the columns of ``trajectory.csv``): ``t`` (n,) s, ``cycle`` (n,)
        int, ``phase`` (n,) str, ``com``/``com_vel``/``com_acc`` (n, 3) the simulated CoM,
        ``com_ref``/``com_vel_ref``/``com_acc_ref`` (n, 3) the plan's, ``dcm``/``dcm_ref``
        (n, 2) m, ``dcm_lo``/``dcm_hi`` (n, 2) m, ``cop``/``cop_ref`` (n, 2) m, ``support_z``
        (n,) m, ``omega`` (n,) 1/s, ``left_foot``/``right_foot`` (n, 3) m,
        ``left_contact``/``right_contact`` (n,) bool."""
    t: FloatArray
    cycle: npt.NDArray[np.int64]
    phase: npt.NDArray[np.str_]
    com: FloatArray
    com_vel: FloatArray
    com_acc: FloatArray
    com_ref: FloatArray
    com_vel_ref: FloatArray
    com_acc_ref: FloatArray
    dcm: FloatArray
    dcm_ref: FloatArray
    dcm_lo: FloatArray
    dcm_hi: FloatArray
    cop: FloatArray
    cop_ref: FloatArray
    support_z: FloatArray
    omega: FloatArray
    left_foot: FloatArray
    right_foot: FloatArray
    left_contact: npt.NDArray[np.bool_]
    right_contact: npt.NDArray[np.bool_]

class Scenario:
    """A walking scenario as the library reads it (docs/scenarios.md): footholds, start,
    pushes, brake, robot and skill, for walking it in another simulator."""

    @staticmethod
    def load(
        scenario: Union[PathLike, str],
        *,
        robot: Optional[str] = None,
        demos: Optional[PathLike] = None,
        formulation: Optional[str] = None,
    ) -> Scenario:
        """A built-in name, a scenario TOML file, or TOML text; the keywords replace the
        scenario's robot, demonstrations and formulation (as the CLI's flags).

        Raises:
            InputError: an unknown scenario or a malformed file (``file``, ``line``, ``field``).
        """
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def robot(self) -> Robot:
        """The robot that walks."""
    @property
    def source_robot(self) -> Robot:
        """The robot the demonstrations were recorded on (Remark 3 scales them)."""
    @property
    def formulation(self) -> str:
        """``safegait`` or ``paper``."""
    @property
    def components(self) -> int:
        """GMM components of the skill."""
    def demonstrations(self) -> list[FloatArray]:
        """The demonstrations as recorded on ``source_robot``: arrays (n, 10) ``t, c, dc,
        ddc`` (canonical frame, right support first), as ``Skill.learn(demos=...)`` takes."""
    @property
    def mass_kg(self) -> Optional[float]:
        """Mass for the impulses of the pushes (kg)."""
    @property
    def footholds(self) -> list[dict[str, Any]]:
        """Every foothold in order: ``index``, ``position`` [x, y, z] (m), ``side``,
        ``step_time_s``, ``double_support_ratio``, ``com_height_m``. Cycle k plans
        footholds k, k+1, k+2 (support on k+1)."""
    @property
    def initial_state(self) -> Optional[FloatArray]:
        """[c, dc, ddc] the first plan starts from (at rest), or None (starts walking)."""
    @property
    def cycles(self) -> int:
        """Two-step plans without a brake (footholds minus 2)."""
    @property
    def cycle_starts(self) -> list[float]:
        """Start time of every cycle without a brake (s)."""
    @property
    def brake_time_s(self) -> Optional[float]:
        """The first cycle starting at or after it is the last plan (run to 2T)."""
    @property
    def pushes(self) -> list[dict[str, Any]]:
        """``time_s``, ``delta_v_mps`` [x, y] (m/s), ``impulse_Ns`` (or None), ``direction``."""
    @property
    def push_sweep_time_s(self) -> float:
        """The push time of ``safegait push-sweep``: the first push, else mid single support
        of the middle cycle (s)."""

class Generator:
    """A baseline of the paper's comparisons (``vanilla_lmpc``, ``lmpc_safe``, ``nmpc_sqp``,
    ``lqr_dcm``) for one robot, planning two steps like `Planner.plan`. LC-KMP is learned:
    use ``Skill.learn(...).planner()``."""

    def __init__(
        self, method: str, robot: Union[Robot, PathLike], formulation: str = "safegait"
    ) -> None:
        """Build ``method`` for ``robot``; ``formulation`` names the rows each plan is
        verified against (and the DCM bounds of `Trajectory.dcm_bounds`).

        Raises:
            InputError: an unknown method or formulation, or ``lc_kmp``.
        """
    def plan(
        self,
        previous: Union[None, Vec3, Footholds] = None,
        current: Optional[Vec3] = None,
        next: Optional[Vec3] = None,
        support: Side = "right",
        state: Optional[State] = None,
        *,
        com_heights: Optional[Vec3] = None,
    ) -> Trajectory:
        """Plan two steps (releases the GIL); arguments as `Planner.plan`.

        Raises:
            InputError: malformed arguments or unreachable footholds.
            SolverError: the method's QP or SQP failed.
        """
    @property
    def name(self) -> str: ...
    @property
    def label(self) -> str:
        """With the paper's reference, e.g. ``vanilla LMPC [43]``."""
    @property
    def formulation(self) -> str: ...
    @property
    def robot(self) -> Robot: ...

class Trajectory:
    """A baseline's two-step CoM trajectory over [0, 2T] (world frame) with its rows'
    phases, DCM bounds and support heights, and the walk's check of it."""

    @property
    def duration(self) -> float:
        """2T (s)."""
    @property
    def generator(self) -> str: ...
    @property
    def footholds(self) -> Footholds: ...
    @property
    def outcome(self) -> Literal["planned", "not_capturable"]: ...
    @property
    def error_m(self) -> Optional[float]:
        """Distance of the start from the requested state when not capturable (m)."""
    @property
    def verified(self) -> bool:
        """No row of the formulation violated on the 1 ms grid (a baseline may violate)."""
    @property
    def report(self) -> dict[str, Any]:
        """``verified``, ``violation_max_grid``, ``violation_max_dense``,
        ``cop_outside_support_max_m``, ``desired_point_error_max_m``, ``plan_ms``,
        ``generator``, ``formulation``, ``outcome``, ``stats``."""
    def eval(self, t: float) -> FloatArray:
        """eta(t) = [c, dc, ddc] at t (s, clamped to [0, 2T]), shape (9,)."""
    def phase(self, t: float) -> Literal["ds1", "ss1", "ds2", "ss2"]: ...
    def dcm_bounds(self, t: float) -> Tuple[Tuple[float, float], Tuple[float, float]]:
        """((x_lo, x_hi), (y_lo, y_hi)) (m, eqs. 19-22)."""
    def support_z(self, t: float) -> float:
        """The support height under the CoM (m), as omega (eq. 8) uses it."""
    def sample(self, dt: float = 0.001) -> dict[str, npt.NDArray[Any]]:
        """The keys of `Plan.sample` every ``dt`` seconds over [0, 2T]."""

def walk(
    scenario: Union[PathLike, str],
    open_loop: bool = False,
    *,
    robot: Optional[str] = None,
    demos: Optional[PathLike] = None,
    formulation: Optional[str] = None,
    generator: str = "lc_kmp",
) -> WalkResult:
    """Walk a scenario in the VHIP simulation (receding horizon; releases the GIL).

    Args:
        scenario: a built-in name (``stairs``, ...), a scenario TOML file, or TOML text.
        open_loop: plan each cycle from the previous plan's state, not the simulated one.
        robot, demos, formulation: replace the scenario's (as the CLI's flags).
        generator: ``lc_kmp`` or a baseline.
    """

def compare(task: str, runs: int = 20, rows: str = "lazy") -> dict[str, Any]:
    """LC-KMP against the paper's baselines on a task: the dict of ``safegait compare --json``."""
