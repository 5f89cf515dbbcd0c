"""Re-measure the numbers of robots/g1.toml on the MuJoCo model of the G1.

PYTHONPATH=crates/safegait-py/python python examples/python/g1_robot_file.py
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "crates/safegait-py/python"))

from safegait.mujoco.model import SOLE_POINTS, load_g1  # noqa: E402
from safegait.mujoco.wbc import solve_stance_ik  # noqa: E402

G = 9.81


def main() -> None:
    g1 = load_g1()
    m = g1.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    sole = d.site_xpos[g1.sole_site["left"]]
    print(f"mass {g1.mass:.3f} kg, {m.nu} actuators, {m.nbody} bodies")
    print(f"zero pose: CoM {d.subtree_com[0][2] - sole[2]:.4f} m above the soles")
    hip = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "left_hip_pitch_link")]
    hip_r = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "left_hip_roll_link")]
    print(f"hip-pitch joint to sole (straight leg) L = {hip[2] - sole[2]:.4f} m")
    print(f"hip-roll joints {2 * hip_r[1]:.4f} m apart; soles {2 * sole[1]:.4f} m apart")
    print(
        f"sole points (heel, toe) x: {SOLE_POINTS[:, 0].min()}, {SOLE_POINTS[:, 0].max()}; y: +-{SOLE_POINTS[:2, 1].max()} (heel), +-{SOLE_POINTS[2:, 1].max()} (toe)"
    )
    ankle = g1.effort[g1.joint_names.index("left_ankle_pitch_joint")]
    print(
        f"ankle pitch effort {ankle} N m -> CoP at most {ankle / (g1.mass * G):.4f} m from the ankle in single support"
    )
    feet = {"left": np.array([0.0, 0.1, 0.0]), "right": np.array([0.0, -0.1, 0.0])}
    for h in (0.58, 0.60, 0.64, 0.68, 0.69):
        q = solve_stance_ik(g1, d, feet, np.array([0.0, 0.0, h]))
        names = ("left_hip_pitch_joint", "left_knee_joint", "left_ankle_pitch_joint")
        ang = [q[g1.qpos_adr[g1.joint_names.index(n)]] for n in names]
        hip_h = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "left_hip_pitch_link")][2]
        print(
            f"z_c {h:.2f}: hip pitch {ang[0]:+.3f}, knee {ang[1]:+.3f}, ankle pitch {ang[2]:+.3f} rad, hip height {hip_h:.3f} m"
        )
    L = hip[2] - sole[2]
    q = solve_stance_ik(g1, d, feet, np.array([0.0, 0.0, 0.64]))
    hip_h = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "left_hip_pitch_link")][2]
    print(
        f"step reach 2 sqrt((0.95 L)^2 - h^2) = {2 * math.sqrt((0.95 * L) ** 2 - hip_h**2):.3f} m"
    )
    print(
        f"omega_min sqrt((g - 0.5) / 0.665) = {math.sqrt((G - 0.5) / 0.665):.4f}; omega_max sqrt((g + 0.5) / 0.615) = {math.sqrt((G + 0.5) / 0.615):.4f}"
    )


if __name__ == "__main__":
    main()
