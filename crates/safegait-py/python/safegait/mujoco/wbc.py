"""Whole-body controller: task-space inverse dynamics as one QP per 1 ms tick.

Variables x = [qdd (nv = 6 + 29), f (3 per contact point)], the contact points being the
four sole corners of every stance foot (world-frame forces). Torques are not variables:
tau = (M qdd + h - Jc^T f)[actuated rows], with h = qfrc_bias - qfrc_passive.

Cost (weighted least squares, `Weights`):
    CoM acceleration      J_com qdd + dJ_com v = ddc_des                   (x, y, z)
    swing foot            J_foot qdd + dJ_foot v = [a_ref + PD; PD_rot]    (6 rows)
    pelvis, torso         J_rot qdd + dJ_rot v = Kp e_R - Kd w             (upright, heading)
    posture               qdd_j = Kp (q0 - q) - Kd dq                      (29 rows)
    regularisation        |qdd|^2, |f|^2
Constraints:
    floating base         M[:6] qdd + h[:6] = Jc[:, :6]^T f                (6 rows)
    stance feet           J_foot qdd + dJ_foot v = -Kd v_foot              (6 rows per foot)
    friction pyramid      |f_x|, |f_y| <= mu f_z, f_z >= 0                 (per point)
    foot load             fz_min(foot) <= sum f_z <= fz_max(foot)          (load ramps; hold)
    torque limits         |tau| <= URDF effort                             (29 x 2 rows)
The CoP inside each sole follows from the unilateral forces at its corners.

The desired CoM acceleration is built in `com_command`: plan acceleration + PD on the CoM
position and velocity + DCM feedback (xi = c + dc / omega).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .model import G1, SIDES, SOLE_POINTS

try:  # pragma: no cover - import guard
    import quadprog
except ImportError:  # pragma: no cover
    quadprog = None
try:  # pragma: no cover - import guard
    import proxsuite
except ImportError:  # pragma: no cover
    proxsuite = None


# Nominal arm and waist pose (rad): arms slightly forward, out and bent.
NOMINAL_UPPER = {
    "waist_yaw_joint": 0.0,
    "waist_roll_joint": 0.0,
    "waist_pitch_joint": 0.0,
    "left_shoulder_pitch_joint": 0.2,
    "left_shoulder_roll_joint": 0.2,
    "left_elbow_joint": 0.9,
    "right_shoulder_pitch_joint": 0.2,
    "right_shoulder_roll_joint": -0.2,
    "right_elbow_joint": 0.9,
}
LEG_JOINTS = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")


@dataclass
class Gains:
    com_kp: float = 30.0  # 1/s^2, CoM position (x, y)
    com_kd: float = 6.0  # 1/s, CoM velocity (x, y)
    dcm_k: float = 12.0  # 1/s^2 on the DCM error: + dcm_k (xi_ref - xi)
    com_kp_z: float = 400.0
    com_kd_z: float = 40.0
    swing_kp: float = 1600.0
    swing_kd: float = 80.0
    swing_rot_kp: float = 900.0
    swing_rot_kd: float = 60.0
    stance_kd: float = 20.0
    pelvis_kp: float = 400.0
    pelvis_kd: float = 40.0
    torso_kp: float = 400.0
    torso_kd: float = 40.0
    posture_kp: float = 100.0
    posture_kd: float = 20.0


@dataclass
class Weights:
    com_xy: float = 1000.0
    com_z: float = 1000.0
    swing: float = 300.0
    pelvis: float = 200.0
    torso: float = 50.0
    posture_leg: float = 0.5
    posture_waist: float = 5.0
    posture_arm: float = 5.0
    reg_qdd: float = 1e-3
    reg_force: float = 1e-5


@dataclass
class TaskTargets:
    com_acc: np.ndarray
    stance: list[str]
    fz_max: dict[str, float]
    swing: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=dict)
    yaw: float = 0.0
    fz_min: dict[str, float] = field(default_factory=dict)


@dataclass
class SolveInfo:
    qdd: np.ndarray
    forces: dict[str, np.ndarray]  # per stance foot, 4 x 3
    tau: np.ndarray
    ms: float  # wall time of the tick's QP build and solve
    status: str
    dyn_residual: float
    cpu_ms: float = 0.0  # CPU time of this thread for the same (no time preempted)


def skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def yaw_matrix(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_error(r: np.ndarray, r_des: np.ndarray) -> np.ndarray:
    """World-frame rotation error taking r to r_des: sin(angle) * axis of r_des r^T."""
    e = r_des @ r.T
    return 0.5 * np.array([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])


def com_command(
    gains: Gains,
    c: np.ndarray,
    dc: np.ndarray,
    c_ref: np.ndarray,
    dc_ref: np.ndarray,
    ddc_ref: np.ndarray,
    dcm_ref: np.ndarray,
    omega: float,
) -> np.ndarray:
    """ddc_des = ddc_ref + Kp (c_ref - c) + Kd (dc_ref - dc) + K_xi (xi_ref - xi) in x, y;
    a stiffer PD in z."""
    a = np.zeros(3)
    xi = c[:2] + dc[:2] / omega
    a[:2] = (
        ddc_ref[:2]
        + gains.com_kp * (c_ref[:2] - c[:2])
        + gains.com_kd * (dc_ref[:2] - dc[:2])
        + gains.dcm_k * (dcm_ref - xi)
    )
    a[2] = ddc_ref[2] + gains.com_kp_z * (c_ref[2] - c[2]) + gains.com_kd_z * (dc_ref[2] - dc[2])
    return a


class WholeBodyController:
    def __init__(
        self,
        g1: G1,
        q_nominal: np.ndarray,
        mu: float = 0.6,
        gains: Gains | None = None,
        weights: Weights | None = None,
        solver: str = "quadprog",
    ) -> None:
        self.g1 = g1
        self.m = g1.model
        self.nv = self.m.nv
        self.q_nominal = q_nominal.copy()
        self.mu = mu
        self.gains = gains or Gains()
        self.weights = weights or Weights()
        self.solver = solver
        if solver == "quadprog" and quadprog is None:
            raise RuntimeError("quadprog is not installed (pip install quadprog)")
        if solver == "proxsuite" and proxsuite is None:
            raise RuntimeError("proxsuite is not installed (pip install proxsuite)")
        nv = self.nv
        self._M = np.zeros((nv, nv))
        self._jcom = np.zeros((3, nv))
        self._jcom_prev: np.ndarray | None = None
        self._jp = np.zeros((3, nv))
        self._jr = np.zeros((3, nv))
        self._jdp = np.zeros((3, nv))
        self._jdr = np.zeros((3, nv))
        self.dt = float(self.m.opt.timestep)
        # posture rows
        w = self.weights
        pw = []
        for name in g1.joint_names:
            if any(k in name for k in ("hip", "knee", "ankle")):
                pw.append(w.posture_leg)
            elif "waist" in name:
                pw.append(w.posture_waist)
            else:
                pw.append(w.posture_arm)
        self._posture_w = np.array(pw)
        self._prox: dict[tuple[int, int, int], object] = {}
        self.failures = 0
        self._rows_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._sel = np.zeros((g1.nu, self.nv))
        self._sel[np.arange(g1.nu), g1.dof_adr] = 1.0

    # ---------------------------------------------------------------- kinematics
    def com_state(self, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        mujoco.mj_jacSubtreeCom(self.m, d, self._jcom, 0)
        return d.subtree_com[0].copy(), self._jcom @ d.qvel

    def _site6(self, d: mujoco.MjData, side: str) -> tuple[np.ndarray, np.ndarray]:
        """6 x nv Jacobian of a sole site and its dJ v."""
        m = self.m
        sid = self.g1.sole_site[side]
        jp = np.zeros((3, self.nv))
        jr = np.zeros((3, self.nv))
        mujoco.mj_jacSite(m, d, jp, jr, sid)
        mujoco.mj_jacDot(m, d, self._jdp, self._jdr, d.site_xpos[sid], self.g1.foot_body[side])
        v = d.qvel
        return np.vstack([jp, jr]), np.concatenate([self._jdp @ v, self._jdr @ v])

    def _body_rot(self, d: mujoco.MjData, body: int) -> tuple[np.ndarray, np.ndarray]:
        jr = np.zeros((3, self.nv))
        mujoco.mj_jacBody(self.m, d, None, jr, body)
        mujoco.mj_jacDot(self.m, d, None, self._jdr, d.xipos[body], body)
        return jr, self._jdr @ d.qvel

    # ---------------------------------------------------------------- QP
    def solve(self, d: mujoco.MjData, tg: TaskTargets) -> SolveInfo:
        t_start = time.perf_counter()
        cpu_start = time.thread_time()
        m, g1, nv, gn, w = self.m, self.g1, self.nv, self.gains, self.weights
        v = d.qvel
        mujoco.mj_fullM(m, d, self._M)
        M = self._M
        h = d.qfrc_bias - d.qfrc_passive
        mujoco.mj_jacSubtreeCom(m, d, self._jcom, 0)
        jcom = self._jcom.copy()
        if self._jcom_prev is None:
            djcom_v = np.zeros(3)
        else:
            djcom_v = (jcom - self._jcom_prev) @ v / self.dt
        self._jcom_prev = jcom

        rows: list[np.ndarray] = []
        rhs: list[np.ndarray] = []

        def task(a: np.ndarray, b: np.ndarray, weight: np.ndarray | float) -> None:
            sw = np.sqrt(weight)
            if np.ndim(sw) == 0:
                rows.append(sw * a)
                rhs.append(sw * b)
            else:
                rows.append(sw[:, None] * a)
                rhs.append(sw * b)

        # CoM
        task(jcom, tg.com_acc - djcom_v, np.array([w.com_xy, w.com_xy, w.com_z]))
        # pelvis and torso orientation: upright, heading yaw
        r_des = yaw_matrix(tg.yaw)
        for body, kp, kd, weight in (
            (g1.pelvis_body, gn.pelvis_kp, gn.pelvis_kd, w.pelvis),
            (g1.torso_body, gn.torso_kp, gn.torso_kd, w.torso),
        ):
            jr, djr_v = self._body_rot(d, body)
            rot = d.xmat[body].reshape(3, 3)
            e = rotation_error(rot, r_des)
            omega = jr @ v
            task(jr, kp * e - kd * omega - djr_v, weight)
        # feet
        stance_j: dict[str, np.ndarray] = {}
        stance_b: dict[str, np.ndarray] = {}
        for side in SIDES:
            j6, dj6v = self._site6(d, side)
            sid = g1.sole_site[side]
            if side in tg.stance:
                stance_j[side] = j6
                stance_b[side] = -dj6v - gn.stance_kd * (j6 @ v)
            elif side in tg.swing:
                p_ref, v_ref, a_ref = tg.swing[side]
                p = d.site_xpos[sid]
                vel6 = j6 @ v
                a_lin = a_ref + gn.swing_kp * (p_ref - p) + gn.swing_kd * (v_ref - vel6[:3])
                rot = d.site_xmat[sid].reshape(3, 3)
                e = rotation_error(rot, r_des)
                a_rot = gn.swing_rot_kp * e - gn.swing_rot_kd * vel6[3:]
                task(j6, np.concatenate([a_lin, a_rot]) - dj6v, w.swing)
        # posture
        q = d.qpos[g1.qpos_adr]
        dq = v[g1.dof_adr]
        task(
            self._sel,
            gn.posture_kp * (self.q_nominal[g1.qpos_adr] - q) - gn.posture_kd * dq,
            self._posture_w,
        )

        a_all = np.vstack(rows)
        b_all = np.concatenate(rhs)

        # contacts
        pts_j: list[np.ndarray] = []
        sides_in = [s for s in SIDES if s in tg.stance]
        for side in sides_in:
            sid = g1.sole_site[side]
            rot = d.site_xmat[sid].reshape(3, 3)
            j6 = stance_j[side]
            for k in range(4):
                r = rot @ SOLE_POINTS[k]
                pts_j.append(j6[:3] - skew(r) @ j6[3:])
        nc = len(pts_j)
        nf = 3 * nc
        n = nv + nf
        jc = np.vstack(pts_j) if nc else np.zeros((0, nv))

        hess = np.zeros((n, n))
        hess[:nv, :nv] = a_all.T @ a_all + w.reg_qdd * np.eye(nv)
        hess[nv:, nv:] = w.reg_force * np.eye(nf)
        grad = np.zeros(n)
        grad[:nv] = -a_all.T @ b_all

        # equalities A x = b
        eq_rows = [np.hstack([M[:6], -jc[:, :6].T])]
        eq_b = [-h[:6]]
        for side in sides_in:
            eq_rows.append(np.hstack([stance_j[side], np.zeros((6, nf))]))
            eq_b.append(stance_b[side])
        a_eq = np.vstack(eq_rows)
        b_eq = np.concatenate(eq_b)

        # inequalities G x <= u
        act = g1.dof_adr
        m_act = M[act]
        h_act = h[act]
        jc_act_t = jc[:, act].T  # nu x nf
        g_tau = np.hstack([m_act, -jc_act_t])
        tmax = g1.effort
        ineq = [g_tau, -g_tau]
        ub = [tmax - h_act, tmax + h_act]
        if nc:
            fr, load = self._contact_rows(nc)
            ineq.append(fr)
            ub.append(np.zeros(5 * nc))
            ineq.append(load)
            ub.append(np.array([tg.fz_max[s] for s in sides_in]))
            ineq.append(-load)
            ub.append(np.array([-tg.fz_min.get(s, 0.0) for s in sides_in]))
        g_in = np.vstack(ineq)
        u_in = np.concatenate(ub)

        x, status = self._qp(hess, grad, a_eq, b_eq, g_in, u_in)
        qdd = x[:nv]
        f = x[nv:]
        tau = m_act @ qdd + h_act - jc_act_t @ f
        tau = np.clip(tau, -tmax, tmax)
        resid = float(np.linalg.norm(M[:6] @ qdd + h[:6] - jc[:, :6].T @ f))
        forces = {s: f[12 * i : 12 * i + 12].reshape(4, 3) for i, s in enumerate(sides_in)}
        ms = (time.perf_counter() - t_start) * 1e3
        cpu_ms = (time.thread_time() - cpu_start) * 1e3
        return SolveInfo(qdd, forces, tau, ms, status, resid, cpu_ms)

    def _contact_rows(self, nc: int) -> tuple[np.ndarray, np.ndarray]:
        """Friction-pyramid rows (5 per point) and foot-load rows (1 per foot), cached."""
        cached = self._rows_cache.get(nc)
        if cached is not None:
            return cached
        nv, mu = self.nv, self.mu
        n = nv + 3 * nc
        fr = np.zeros((5 * nc, n))
        for k in range(nc):
            c0 = nv + 3 * k
            r0 = 5 * k
            fr[r0, [c0, c0 + 2]] = [1.0, -mu]
            fr[r0 + 1, [c0, c0 + 2]] = [-1.0, -mu]
            fr[r0 + 2, [c0 + 1, c0 + 2]] = [1.0, -mu]
            fr[r0 + 3, [c0 + 1, c0 + 2]] = [-1.0, -mu]
            fr[r0 + 4, c0 + 2] = -1.0
        load = np.zeros((nc // 4, n))
        for i in range(nc // 4):
            for k in range(4):
                load[i, nv + 3 * (4 * i + k) + 2] = 1.0
        self._rows_cache[nc] = (fr, load)
        return fr, load

    def _qp(
        self,
        hess: np.ndarray,
        grad: np.ndarray,
        a_eq: np.ndarray,
        b_eq: np.ndarray,
        g_in: np.ndarray,
        u_in: np.ndarray,
    ) -> tuple[np.ndarray, str]:
        if self.solver == "quadprog":
            c_mat = np.vstack([a_eq, -g_in]).T
            b_vec = np.concatenate([b_eq, -u_in])
            try:
                x = quadprog.solve_qp(hess, -grad, c_mat, b_vec, len(b_eq))[0]
                return x, "ok"
            except ValueError:
                self.failures += 1
                # drop the torque limits (the actuators clip) and retry
                nt = 2 * self.g1.nu
                c_mat = np.vstack([a_eq, -g_in[nt:]]).T
                b_vec = np.concatenate([b_eq, -u_in[nt:]])
                try:
                    x = quadprog.solve_qp(hess, -grad, c_mat, b_vec, len(b_eq))[0]
                    return x, "no-torque-limits"
                except ValueError:
                    x = np.linalg.lstsq(
                        np.vstack([hess, a_eq]), np.concatenate([-grad, b_eq]), rcond=None
                    )[0]
                    return x, "failed"
        # proxsuite dense, one solver object per problem shape, warm started
        key = (hess.shape[0], a_eq.shape[0], g_in.shape[0])
        qp = self._prox.get(key)
        lower = np.full_like(u_in, -1e20)
        if qp is None:
            qp = proxsuite.proxqp.dense.QP(key[0], key[1], key[2])
            qp.settings.eps_abs = 1e-7
            qp.settings.eps_rel = 0.0
            qp.settings.verbose = False
            qp.init(hess, grad, a_eq, b_eq, g_in, lower, u_in)
            self._prox[key] = qp
        else:
            qp.update(hess, grad, a_eq, b_eq, g_in, lower, u_in)
        qp.solve()
        status = str(qp.results.info.status)
        ok = "SOLVED" in status
        if not ok:
            self.failures += 1
        return qp.results.x.copy(), "ok" if ok else status


def solve_stance_ik(
    g1: G1,
    d: mujoco.MjData,
    feet: dict[str, np.ndarray],
    com: np.ndarray,
    yaw: float = 0.0,
    upper: dict[str, float] | None = None,
    iterations: int = 100,
) -> np.ndarray:
    """qpos with the pelvis upright (heading yaw), both soles flat at `feet` and the CoM at
    `com`, the upper body at `upper` (default `NOMINAL_UPPER`); base position and the 12
    leg joints solved by Gauss-Newton."""
    m = g1.model
    q = d.qpos
    q[:] = 0.0
    q[2] = com[2] + 0.08
    q[3:7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    jid = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j): j for j in range(m.njnt)}
    for name, val in (upper or NOMINAL_UPPER).items():
        q[m.jnt_qposadr[jid[name]]] = val
    for s in SIDES:
        q[m.jnt_qposadr[jid[f"{s}_hip_pitch_joint"]]] = -0.4
        q[m.jnt_qposadr[jid[f"{s}_knee_joint"]]] = 0.8
        q[m.jnt_qposadr[jid[f"{s}_ankle_pitch_joint"]]] = -0.4
    q[0:2] = com[:2]
    cols = [0, 1, 2] + [int(m.jnt_dofadr[jid[f"{s}_{j}_joint"]]) for s in SIDES for j in LEG_JOINTS]
    r_des = yaw_matrix(yaw)
    jp = np.zeros((3, m.nv))
    jr = np.zeros((3, m.nv))
    jc = np.zeros((3, m.nv))
    for _ in range(iterations):
        mujoco.mj_forward(m, d)
        rows = []
        errs = []
        for s in SIDES:
            sid = g1.sole_site[s]
            mujoco.mj_jacSite(m, d, jp, jr, sid)
            rows += [jp.copy(), jr.copy()]
            errs += [
                feet[s] - d.site_xpos[sid],
                rotation_error(d.site_xmat[sid].reshape(3, 3), r_des),
            ]
        mujoco.mj_jacSubtreeCom(m, d, jc, 0)
        rows.append(jc.copy())
        errs.append(com - d.subtree_com[0])
        jac = np.vstack(rows)[:, cols]
        err = np.concatenate(errs)
        if np.linalg.norm(err) < 1e-10:
            break
        dq = np.linalg.lstsq(jac, err, rcond=None)[0]
        vel = np.zeros(m.nv)
        vel[cols] = dq
        mujoco.mj_integratePos(m, q, vel, 1.0)
    mujoco.mj_forward(m, d)
    return q.copy()
