"""Measured quantities: CoM from the model, CoP from the contact forces, DCM, falls."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .model import G1, SIDES


@dataclass
class ContactMeasure:
    """Ground reaction on the feet (world frame) and the CoP."""

    force: dict[str, np.ndarray]  # net force per foot
    fz: dict[str, float]
    cop_foot: dict[str, np.ndarray | None]  # per-foot CoP (x, y)
    cop: np.ndarray | None  # net CoP in the plane z = plane_z
    other_contact: str | None  # name of a non-foot body touching the terrain


def com_position(d: mujoco.MjData) -> np.ndarray:
    return d.subtree_com[0].copy()


def com_jacobian(m: mujoco.MjModel, d: mujoco.MjData, out: np.ndarray | None = None) -> np.ndarray:
    jac = np.zeros((3, m.nv)) if out is None else out
    mujoco.mj_jacSubtreeCom(m, d, jac, 0)
    return jac


def contact_measure(g1: G1, d: mujoco.MjData, plane_z: float) -> ContactMeasure:
    """Sum the MuJoCo contact forces per foot; CoP of the feet at height plane_z.

    The CoP is the point of the plane z = plane_z where the moment of the ground reaction
    about horizontal axes vanishes: p = sum(f_z r - f_xy (r_z - plane_z)) / sum(f_z).
    """
    m = g1.model
    force = {s: np.zeros(3) for s in SIDES}
    mom = {s: np.zeros(2) for s in SIDES}
    other: str | None = None
    f6 = np.zeros(6)
    floor = set(g1.floor_geoms)
    for i in range(d.ncon):
        c = d.contact[i]
        g_a, g_b = int(c.geom1), int(c.geom2)
        if g_a in floor and g_b not in floor:
            robot_geom, sign = g_b, 1.0
        elif g_b in floor and g_a not in floor:
            robot_geom, sign = g_a, -1.0
        else:
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        frame = c.frame.reshape(3, 3)
        # force on geom2 from geom1, in world coordinates
        fw = frame.T @ f6[:3] * sign
        side = g1.foot_of_geom(robot_geom)
        if side is None:
            if f6[0] > 1e-6:
                other = mujoco.mj_id2name(
                    m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[robot_geom])
                )
            continue
        r = c.pos
        force[side] += fw
        mom[side] += fw[2] * r[:2] - fw[:2] * (r[2] - plane_z)
    fz = {s: float(force[s][2]) for s in SIDES}
    cop_foot = {s: (mom[s] / fz[s] if fz[s] > 1.0 else None) for s in SIDES}
    total = fz["left"] + fz["right"]
    cop = (mom["left"] + mom["right"]) / total if total > 1.0 else None
    return ContactMeasure(force, fz, cop_foot, cop, other)


def dcm(com: np.ndarray, com_vel: np.ndarray, omega: float) -> np.ndarray:
    """xi = c + dc / omega (eq. 9), horizontal."""
    return com[:2] + com_vel[:2] / omega


def tilt_deg(d: mujoco.MjData, body: int) -> float:
    """Angle between the body's z axis and the vertical."""
    zaxis = d.xmat[body].reshape(3, 3)[:, 2]
    return float(np.degrees(np.arccos(np.clip(zaxis[2], -1.0, 1.0))))


def patch_corners(
    sole_pos: np.ndarray, yaw: float, patch: tuple[float, float, float, float], side: str
) -> np.ndarray:
    """Corners (4 x 2) of a foot patch (x_min, x_max, y_min, y_max for the RIGHT foot; the
    left foot mirrors y) around a sole point."""
    x0, x1, y0, y1 = patch
    if side == "left":
        y0, y1 = -y1, -y0
    c, s = np.cos(yaw), np.sin(yaw)
    pts = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    rot = np.array([[c, -s], [s, c]])
    return sole_pos[:2] + pts @ rot.T


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, float)))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o: tuple, a: tuple, b: tuple) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def distance_outside(point: np.ndarray, hull: np.ndarray) -> float:
    """Distance from a point to a convex polygon (0 inside)."""
    n = len(hull)
    inside = True
    for i in range(n):
        a, b = hull[i], hull[(i + 1) % n]
        if (b[0] - a[0]) * (point[1] - a[1]) - (b[1] - a[1]) * (point[0] - a[0]) < 0:
            inside = False
            break
    if inside:
        return 0.0
    best = np.inf
    for i in range(n):
        a, b = hull[i], hull[(i + 1) % n]
        ab = b - a
        u = float(np.clip(np.dot(point - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0))
        best = min(best, float(np.linalg.norm(point - (a + u * ab))))
    return best
