"""Swing-foot trajectories with an apex over the terrain.

The sole point (the foothold point of the swing foot) goes from its lift-off position to
its target in three overlapping minimum-jerk pieces of the normalised time s in [0, 1]:

* vertical rise from the start height to the apex over s in [0, RISE_END],
* horizontal motion over s in [H_START, H_END] (the foot leaves and reaches the ground
  nearly vertically, so it neither scuffs nor hits the edge of the next stair),
* vertical descent from the apex to the target over s in [FALL_START, 1], ending
  `TOUCHDOWN_DEPTH` below the target so that the foot loads the ground at the planned
  touchdown even with a few millimetres of error.

The apex is `max(start z, target z, terrain under the path) + clearance`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RISE_END = 0.45
FALL_START = 0.55
H_START = 0.1
H_END = 0.85
TOUCHDOWN_DEPTH = 0.003
LATE_DESCENT_MPS = 0.1  # after the planned touchdown, keep going down at this speed


def min_jerk(s: float) -> tuple[float, float, float]:
    """Minimum-jerk profile on [0, 1]: value, first and second derivative in s."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    s2 = s * s
    s3 = s2 * s
    return (
        10 * s3 - 15 * s3 * s + 6 * s3 * s2,
        30 * s2 - 60 * s3 + 30 * s2 * s2,
        60 * s - 180 * s2 + 120 * s3,
    )


def _piece(s: float, a: float, b: float) -> tuple[float, float, float]:
    """Min-jerk over [a, b] of s, derivatives in s."""
    u, du, ddu = min_jerk((s - a) / (b - a))
    k = 1.0 / (b - a)
    return u, du * k, ddu * k * k


@dataclass(frozen=True)
class SwingTrajectory:
    start: np.ndarray
    target: np.ndarray
    t0: float
    t1: float
    apex_z: float

    @staticmethod
    def make(
        start: np.ndarray,
        target: np.ndarray,
        t0: float,
        t1: float,
        clearance: float,
        terrain_max_z: float = 0.0,
    ) -> "SwingTrajectory":
        apex = max(float(start[2]), float(target[2]), terrain_max_z) + clearance
        return SwingTrajectory(np.array(start, float), np.array(target, float), t0, t1, apex)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration of the sole point at time t."""
        dur = self.t1 - self.t0
        if t > self.t1:
            # late touchdown: keep descending slowly until contact is detected
            late = t - self.t1
            p = self.target.copy()
            p[2] -= TOUCHDOWN_DEPTH + LATE_DESCENT_MPS * late
            v = np.array([0.0, 0.0, -LATE_DESCENT_MPS])
            return p, v, np.zeros(3)
        s = min(max((t - self.t0) / dur, 0.0), 1.0)
        p = np.zeros(3)
        v = np.zeros(3)
        a = np.zeros(3)
        u, du, ddu = _piece(s, H_START, H_END)
        dxy = self.target[:2] - self.start[:2]
        p[:2] = self.start[:2] + u * dxy
        v[:2] = du * dxy
        a[:2] = ddu * dxy
        z_end = self.target[2] - TOUCHDOWN_DEPTH
        if s <= RISE_END:
            u, du, ddu = _piece(s, 0.0, RISE_END)
            dz = self.apex_z - self.start[2]
            p[2] = self.start[2] + u * dz
        elif s < FALL_START:
            u, du, ddu, dz = 0.0, 0.0, 0.0, 0.0
            p[2] = self.apex_z
        else:
            u, du, ddu = _piece(s, FALL_START, 1.0)
            dz = z_end - self.apex_z
            p[2] = self.apex_z + u * dz
        v[2] = du * dz
        a[2] = ddu * dz
        return p, v / dur, a / (dur * dur)
