"""Contact state machine driven by the plan's phases.

Each foot is `stance` or `swing`. The plan's contact flags give, per foot, the lift-off
time (double support -> single support) and the planned touchdown (the next double
support). A foot lifts at its planned lift-off, after its maximum normal force has been
ramped down over `unload_s` (the weight moves to the other foot first). It lands when
contact is detected (normal force above `touch_force_n`) in the last part of the swing,
or at the latest `late_s` after the planned touchdown; its maximum normal force then
ramps up over `load_s`.

The last swing of a walk (the plan's `ss2`, which ends on one foot) becomes a closing
step: the foot is put down beside the last stance foot at the plan's end, so that the
robot stops on both feet.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .swing import SwingTrajectory

SIDES = ("left", "right")


@dataclass(frozen=True)
class SwingPhase:
    side: str
    t_lift: float
    t_land: float
    start: np.ndarray
    target: np.ndarray
    closing: bool = False


def swings_from_flags(
    t: np.ndarray,
    flags: dict[str, np.ndarray],
    feet: dict[str, np.ndarray],
    end_time: float,
    closing_width: float,
) -> list[SwingPhase]:
    """Every swing of the plan, in time order, from its per-tick contact flags."""
    out: list[SwingPhase] = []
    for side in SIDES:
        f = flags[side]
        i = 1
        n = len(t)
        while i < n:
            if f[i - 1] and not f[i]:
                lift = i
                j = lift
                while j < n and not f[j]:
                    j += 1
                start = feet[side][lift - 1].copy()
                if j < n:
                    out.append(
                        SwingPhase(side, float(t[lift]), float(t[j]), start, feet[side][j].copy())
                    )
                else:
                    other = "right" if side == "left" else "left"
                    stance = feet[other][-1].copy()
                    target = stance.copy()
                    target[1] += closing_width if side == "left" else -closing_width
                    out.append(
                        SwingPhase(
                            side,
                            float(t[lift]),
                            max(end_time, float(t[lift]) + 0.3),
                            start,
                            target,
                            True,
                        )
                    )
                i = j
            else:
                i += 1
    out.sort(key=lambda s: s.t_lift)
    return out


@dataclass
class FootState:
    side: str
    stance: bool = True
    swing: SwingPhase | None = None
    trajectory: SwingTrajectory | None = None
    touchdown_time: float = -1e9
    lift_time: float = -1e9


@dataclass
class ContactStateMachine:
    swings: list[SwingPhase]
    clearance: float = 0.05
    unload_s: float = 0.05
    load_s: float = 0.03
    touch_force_n: float = 30.0
    late_s: float = 0.12
    early_fraction: float = 0.7
    full_force_n: float = 1000.0
    min_force_n: float = 0.0
    feet: dict[str, FootState] = field(default_factory=dict)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    terrain_height: object = None  # callable (x, y) -> z, max height along a path

    def __post_init__(self) -> None:
        self.feet = {s: FootState(s) for s in SIDES}
        self._next = {s: [w for w in self.swings if w.side == s] for s in SIDES}

    def _upcoming(self, side: str) -> SwingPhase | None:
        q = self._next[side]
        return q[0] if q else None

    def update(
        self, t: float, measured_fz: dict[str, float], sole_pos: dict[str, np.ndarray]
    ) -> None:
        for side in SIDES:
            st = self.feet[side]
            if st.stance:
                w = self._upcoming(side)
                if w is not None and t >= w.t_lift:
                    self._next[side].pop(0)
                    st.stance = False
                    st.swing = w
                    st.lift_time = t
                    top = 0.0
                    if callable(self.terrain_height):
                        top = float(self.terrain_height(sole_pos[side], w.target))
                    st.trajectory = SwingTrajectory.make(
                        sole_pos[side].copy(), w.target, t, w.t_land, self.clearance, top
                    )
                    self.events.append((t, side, "lift"))
            else:
                assert st.swing is not None
                w = st.swing
                dur = w.t_land - w.t_lift
                touched = measured_fz[side] > self.touch_force_n
                if (
                    touched and t >= w.t_lift + self.early_fraction * dur
                ) or t >= w.t_land + self.late_s:
                    st.stance = True
                    st.touchdown_time = t
                    st.trajectory = None
                    self.events.append((t, side, "touchdown" if touched else "touchdown-forced"))

    def fz_max(self, side: str, t: float) -> float:
        """Largest normal force the controller may ask of this foot now."""
        st = self.feet[side]
        if not st.stance:
            return 0.0
        scale = 1.0
        w = self._upcoming(side)
        if w is not None and w.t_lift - t < self.unload_s:
            scale = min(scale, max(w.t_lift - t, 0.0) / self.unload_s)
        since = t - st.touchdown_time
        if since < self.load_s:
            scale = min(scale, max(since, 0.0) / self.load_s)
        return max(self.full_force_n * scale, 5.0)

    def stance_sides(self) -> list[str]:
        return [s for s in SIDES if self.feet[s].stance]

    def swing_target(self, side: str, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        st = self.feet[side]
        if st.stance or st.trajectory is None:
            return None
        return st.trajectory.at(t)

    def swing_progress(self, side: str, t: float) -> float:
        st = self.feet[side]
        if st.stance or st.swing is None:
            return 0.0
        w = st.swing
        return (t - w.t_lift) / max(w.t_land - w.t_lift, 1e-6)
