"""Whole-body check: the Unitree G1 in MuJoCo walks safegait's plans (issue 21).

Needs the PyPI packages mujoco, example-robot-data, numpy, scipy, quadprog (and
matplotlib for the plots); the walk test also needs the safegait CLI
(target/release/safegait, or SAFEGAIT_BIN). Figures are recomputed here from the raw
per-tick rows and from safegait's own trajectory.csv, not read from the summary.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import pytest

PY = Path(__file__).resolve().parents[1] / "python"
if str(PY) not in sys.path:
    sys.path.insert(0, str(PY))

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("quadprog")

from safegait.mujoco.contacts import swings_from_flags  # noqa: E402
from safegait.mujoco.measure import convex_hull, distance_outside, patch_corners  # noqa: E402
from safegait.mujoco.model import SIDES, SOLE_POINTS, load_g1, urdf_efforts  # noqa: E402
from safegait.mujoco.plan_source import REPO_ROOT, safegait_binary  # noqa: E402
from safegait.mujoco.run import (  # noqa: E402
    TRAJECTORY_COLUMNS,
    WalkConfig,
    terrain_from_footholds,
    walk,
)
from safegait.mujoco.swing import SwingTrajectory  # noqa: E402
from safegait.mujoco.wbc import (  # noqa: E402
    TaskTargets,
    WholeBodyController,
    skew,
    solve_stance_ik,
)

G = 9.81


@pytest.fixture(scope="module")
def g1():
    return load_g1()


def test_model_loader(g1) -> None:
    m = g1.model
    assert 32.5 < g1.mass < 34.5
    assert abs(float(np.sum(m.body_mass)) - g1.mass) < 1e-9
    assert m.nu == 29
    assert m.nv == 35 and m.nq == 36  # free joint + 29 hinges
    # two feet, each with its four sole spheres as its only collision geoms
    for s in SIDES:
        geoms = g1.foot_geoms[s]
        assert len(geoms) == 4
        assert all(m.geom_type[gid] == mujoco.mjtGeom.mjGEOM_SPHERE for gid in geoms)
    assert g1.foot_body["left"] != g1.foot_body["right"]
    # actuator limits are the URDF's effort attributes, read independently here
    efforts = urdf_efforts(g1.urdf_path.read_text())
    for a in range(m.nu):
        jname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.actuator_trnid[a, 0]))
        assert m.actuator_ctrlrange[a, 1] == pytest.approx(efforts[jname])
    # meshes resolved (visual geoms present), zero pose CoM about 0.7 m above the soles
    assert any(m.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH for i in range(m.ngeom))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    sole_z = d.site_xpos[g1.sole_site["left"]][2]
    assert 0.66 < d.subtree_com[0][2] - sole_z < 0.74
    # the sole site sits on the bottom of the contact spheres
    for gid in g1.foot_geoms["left"]:
        bottom = d.geom_xpos[gid][2] - m.geom_size[gid][0]
        assert bottom == pytest.approx(sole_z, abs=1e-9)


def _standing(g1, com_offset_y: float = 0.0):
    m = g1.model
    d = mujoco.MjData(m)
    feet = {"left": np.array([0.0, 0.1, 0.0]), "right": np.array([0.0, -0.1, 0.0])}
    com = np.array([0.0, com_offset_y, 0.64])
    q = solve_stance_ik(g1, d, feet, com)
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    return d, q, feet, com


def test_stance_ik(g1) -> None:
    d, q, feet, com = _standing(g1, -0.03)
    assert np.allclose(d.subtree_com[0], com, atol=1e-6)
    for s in SIDES:
        assert np.allclose(d.site_xpos[g1.sole_site[s]], feet[s], atol=1e-6)
        assert d.site_xmat[g1.sole_site[s]].reshape(3, 3)[2, 2] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("solver", ["quadprog", "proxsuite"])
def test_qp_standing_forces_and_dynamics(g1, solver: str) -> None:
    if solver == "proxsuite":
        pytest.importorskip("proxsuite")
    m = g1.model
    d, q, feet, com = _standing(g1, -0.03)
    mujoco.mj_step1(m, d)  # computes M, bias, passive forces of this state
    wbc = WholeBodyController(g1, q, solver=solver)
    info = wbc.solve(
        d,
        TaskTargets(np.zeros(3), ["left", "right"], {"left": 1000.0, "right": 1000.0}),
    )
    assert info.status == "ok"
    f_all = np.vstack([info.forces[s] for s in SIDES])
    # at rest with zero CoM acceleration the ground carries the weight
    assert f_all[:, 2].sum() == pytest.approx(g1.mass * G, rel=2e-3)
    assert np.all(f_all[:, 2] >= -1e-6)
    assert np.all(np.abs(f_all[:, :2]) <= 0.6 * f_all[:, 2:3] + 1e-6)
    # net horizontal force ~ 0 and the CoP (from the point forces) under the CoM
    assert np.linalg.norm(f_all[:, :2].sum(axis=0)) < 1.0
    pts = []
    for s in SIDES:
        rot = d.site_xmat[g1.sole_site[s]].reshape(3, 3)
        pts += [d.site_xpos[g1.sole_site[s]] + rot @ p for p in SOLE_POINTS]
    pts = np.array(pts)
    cop = (f_all[:, 2:3] * pts[:, :2]).sum(axis=0) / f_all[:, 2].sum()
    assert np.allclose(cop, com[:2], atol=3e-3)
    # full dynamics residual with an independently built contact Jacobian (mj_jac)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    jc = []
    for s in SIDES:
        for p in pts[:4] if s == "left" else pts[4:]:
            jp = np.zeros((3, m.nv))
            mujoco.mj_jac(m, d, jp, None, p, g1.foot_body[s])
            jc.append(jp)
    jc = np.vstack(jc)
    gen = np.zeros(m.nv)
    gen[g1.dof_adr] = info.tau
    resid = M @ info.qdd + d.qfrc_bias - d.qfrc_passive - gen - jc.T @ f_all.reshape(-1)
    assert np.abs(resid).max() < 1e-6
    assert np.all(np.abs(info.tau) <= g1.effort + 1e-9)
    assert skew(np.array([1.0, 2.0, 3.0])) @ np.array([4.0, 5.0, 6.0]) == pytest.approx(
        np.cross([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
    )


def test_standing_balance_in_simulation(g1) -> None:
    """Half a second of closed-loop standing: the CoM stays put, the feet do not move."""
    from safegait.mujoco.wbc import com_command

    m = g1.model
    d, q, feet, com = _standing(g1, -0.03)
    wbc = WholeBodyController(g1, q)
    for _ in range(500):
        mujoco.mj_step1(m, d)
        c, dc = wbc.com_state(d)
        a = com_command(wbc.gains, c, dc, com, np.zeros(3), np.zeros(3), com[:2], 3.9)
        info = wbc.solve(d, TaskTargets(a, ["left", "right"], {"left": 1000.0, "right": 1000.0}))
        d.ctrl[:] = info.tau
        mujoco.mj_step2(m, d)
    assert np.linalg.norm(d.subtree_com[0] - com) < 3e-3
    for s in SIDES:
        assert np.linalg.norm(d.site_xpos[g1.sole_site[s]][:2] - feet[s][:2]) < 1e-3


def test_swing_trajectory_apex_and_ends() -> None:
    start, target = np.array([0.0, 0.1, 0.0]), np.array([0.25, 0.1, 0.05])
    tr = SwingTrajectory.make(start, target, 1.0, 1.6, clearance=0.05, terrain_max_z=0.05)
    ts = np.linspace(1.0, 1.6, 601)
    p = np.array([tr.at(t)[0] for t in ts])
    assert np.allclose(p[0], start)
    assert np.allclose(p[-1][:2], target[:2]) and p[-1][2] < target[2]
    assert p[:, 2].max() == pytest.approx(0.10, abs=1e-9)
    # while the sole crosses the front edge of the target's tread (toe over it, heel not
    # yet), it is above the tread
    edge = target[0] + SOLE_POINTS[:, 0].min() - 0.03
    crossing = (p[:, 0] + SOLE_POINTS[:, 0].max() > edge) & (
        p[:, 0] + SOLE_POINTS[:, 0].min() < edge
    )
    assert crossing.any()
    assert np.all(p[crossing, 2] > target[2] + 0.01)
    # velocity is the derivative of position
    v_num = np.gradient(p, ts, axis=0)
    v = np.array([tr.at(t)[1] for t in ts])
    assert np.abs(v_num[5:-5] - v[5:-5]).max() < 5e-3


def test_terrain_staircase_and_stones() -> None:
    stairs = [
        (0.0, 0.1, 0.0, "left"),
        (0.0, -0.1, 0.0, "right"),
        (0.25, 0.1, 0.05, "left"),
        (0.5, -0.1, 0.1, "right"),
    ]
    boxes = terrain_from_footholds(stairs)
    assert [round(b.top, 6) for b in boxes] == [0.05, 0.1]
    for x, y, z, _ in stairs[2:]:
        under = [
            b
            for b in boxes
            if abs(b.center[0] - x) <= b.half_size[0] and abs(b.center[1] - y) <= b.half_size[1]
        ]
        assert max(b.top for b in under) == pytest.approx(z)
        # the whole sole is on its tread
        for px in (x + SOLE_POINTS[:, 0].min(), x + SOLE_POINTS[:, 0].max()):
            tops = [b.top for b in boxes if abs(b.center[0] - px) <= b.half_size[0]]
            assert max(tops) == pytest.approx(z)
    stones = [
        (0.0, 0.1, 0.0, "left"),
        (0.0, -0.1, 0.0, "right"),
        (0.1, 0.1, 0.03, "left"),
        (0.2, -0.1, 0.0, "right"),
    ]
    boxes = terrain_from_footholds(stones)
    assert len(boxes) == 1 and boxes[0].top == pytest.approx(0.03)


def test_swings_from_flags_closing_step() -> None:
    t = np.arange(0, 1.0, 0.001)
    left = (t < 0.1) | (t >= 0.6)
    right = t < 0.7
    flags = {"left": left, "right": right}
    feet = {
        "left": np.where((t >= 0.6)[:, None], [0.1, 0.1, 0.0], [0.0, 0.1, 0.0]),
        "right": np.tile([0.0, -0.1, 0.0], (len(t), 1)),
    }
    sw = swings_from_flags(t, flags, feet, end_time=1.0, closing_width=0.2)
    assert [(s.side, round(s.t_lift, 3)) for s in sw] == [("left", 0.1), ("right", 0.7)]
    assert np.allclose(sw[0].target, [0.1, 0.1, 0.0])
    assert sw[1].closing and np.allclose(sw[1].target, [0.1, -0.1, 0.0])


def _read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path) as f:
        r = csv.DictReader(line for line in f if not line.startswith("#"))
        return list(r.fieldnames or []), list(r)


@pytest.mark.skipif(not safegait_binary().is_file(), reason="target/release/safegait not built")
def test_walk_g1_flat(tmp_path: Path) -> None:
    from safegait.mujoco.plan_source import CliWalkPlanSource

    plan_dir = tmp_path / "plan"
    source = CliWalkPlanSource(REPO_ROOT / "scenarios" / "g1-flat.toml", out_dir=plan_dir)
    result = walk(source, WalkConfig(record_frames=0))
    rows = result.rows
    col = {c: i for i, c in enumerate(TRAJECTORY_COLUMNS)}
    t = rows[:, col["t"]]
    walking = t >= 0

    # no fall: pelvis high, torso upright, only the soles touched the ground
    assert not result.summary["fell"]
    assert rows[:, col["pelvis_z"]].min() > 0.6
    assert rows[:, col["torso_tilt_deg"]].max() < 10.0
    assert t[-1] >= source.duration + 1.0  # walked the whole plan and held

    # at least 6 steps: touchdowns counted from the measured contact flags
    touchdowns = 0
    for s in SIDES:
        c = rows[walking, col[f"{s}_contact"]] > 0.5
        touchdowns += int(np.sum(~c[:-1] & c[1:]))
    assert touchdowns >= 6

    # the reference tracked is safegait's planned CoM (its trajectory.csv, read here)
    names, plan_rows = _read_csv(plan_dir / "trajectory.csv")
    plan_t = np.array([float(r["t"]) for r in plan_rows])
    plan_c = np.array([[float(r[f"ref_c{a}"]) for a in "xyz"] for r in plan_rows])
    idx = np.clip(np.round(t[walking] / 0.001).astype(int), 0, len(plan_t) - 1)
    assert np.allclose(rows[walking, col["ref_cx"] : col["ref_cx"] + 3], plan_c[idx], atol=1e-9)
    c_meas = rows[walking, col["cx"] : col["cx"] + 3]
    err = np.linalg.norm(c_meas - plan_c[idx], axis=1)
    assert err.max() < 0.02
    assert np.sqrt(np.mean(err**2)) < 0.01

    # the walk went where the plan goes: 1 m forward
    assert c_meas[-1, 0] == pytest.approx(plan_c[-1, 0], abs=0.02)
    assert c_meas[-1, 0] > 0.9

    # CoP from the contact forces inside the foot patches of the feet in contact
    patch = (-0.05, 0.10, -0.025, 0.025)
    outside = []
    for k in np.flatnonzero(walking):
        cop = rows[k, col["cop_x"] : col["cop_x"] + 2]
        if np.isnan(cop).any():
            continue
        corners = [
            patch_corners(rows[k, col[f"{s}_x"] : col[f"{s}_x"] + 3], 0.0, patch, s)
            for s in SIDES
            if rows[k, col[f"{s}_contact"]] > 0.5
        ]
        if not corners:  # a touch below the 5 N contact threshold
            continue
        outside.append(distance_outside(cop, convex_hull(np.vstack(corners))))
    outside = np.array(outside)
    assert len(outside) > 0.9 * walking.sum()
    assert np.percentile(outside, 99.5) < 0.005
    assert outside.max() < 0.03

    # stopped: CoM speed, both feet down, DCM inside the support polygon at the end
    speed = np.linalg.norm(rows[:, col["dcx"] : col["dcx"] + 3], axis=1)
    assert speed[t > t[-1] - 0.2].max() < 0.01
    last = rows[-1]
    assert last[col["left_contact"]] > 0.5 and last[col["right_contact"]] > 0.5
    xi = last[col["cx"] : col["cx"] + 2] + last[col["dcx"] : col["dcx"] + 2] / last[col["omega"]]
    corners = [patch_corners(last[col[f"{s}_x"] : col[f"{s}_x"] + 3], 0.0, patch, s) for s in SIDES]
    assert distance_outside(xi, convex_hull(np.vstack(corners))) == 0.0
    # DCM at the stop close to the plan's final DCM (from safegait's own file)
    xi_plan = np.array([float(plan_rows[-1]["dcm_ref_x"]), float(plan_rows[-1]["dcm_ref_y"])])
    assert np.linalg.norm(xi - xi_plan) < 0.01
