"""Plan the paper's Task 2 and draw its Fig. 9: the DCM with its capture bounds per phase.

The DCM (eq. 9, with the true omega of eq. 8) of the LC-KMP plan stays inside the one-step
capture region during the first step and inside the next foot's zero-step region during the
second (eqs. 19-22); the bounds change with the phase (ds1, ss1, ds2, ss2; eq. 18). Drawn
from ``plan.sample()`` at 1 kHz.

    python examples/python/plan_fig9.py [--out fig9.png]
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import safegait as sg  # noqa: E402

PHASES = {
    "ds1": ("1st double support", "#9ecae1"),
    "ss1": ("1st single support (one-step region)", "#c6dbef"),
    "ds2": ("2nd double support", "#fdd0a2"),
    "ss2": ("2nd single support (zero-step region: next foot)", "#c7e9c0"),
}


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", default="fig9.png", help="PNG file to write")
    ap.add_argument("--robot", default="walker2", help="a built-in robot or a robot file")
    args = ap.parse_args()

    robot = sg.Robot.load(args.robot)
    skill = sg.Skill.learn(robot)
    plan = skill.planner().plan(task="task2")
    s = plan.sample()  # 1 kHz
    t, phase = s["t"], s["phase"]
    report = plan.report

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 7.5), constrained_layout=True)
    for axis, (ax, name) in enumerate(zip(axes, "xy")):
        for p, (label, color) in PHASES.items():
            idx = np.flatnonzero(phase == p)
            # Include the next sample so that the regions of consecutive phases touch.
            idx = np.append(idx, min(idx[-1] + 1, len(t) - 1))
            ax.fill_between(
                t[idx],
                s["dcm_lo"][idx, axis],
                s["dcm_hi"][idx, axis],
                color=color,
                alpha=0.8,
                lw=0,
                label=f"capture region, {label}",
            )
            ax.plot(t[idx], s["dcm_lo"][idx, axis], color="0.45", lw=0.8)
            ax.plot(t[idx], s["dcm_hi"][idx, axis], color="0.45", lw=0.8)
        ax.plot(t, s["dcm"][:, axis], color="#e6a100", lw=2.2, label="DCM (varying omega)")
        ax.plot(t, s["com"][:, axis], color="k", lw=1.0, ls="--", label="CoM")
        for p in ("ss1", "ds2", "ss2"):
            ax.axvline(t[np.argmax(phase == p)], color="0.3", lw=0.6, ls=":")
        ax.set_ylabel(f"{name} (m)")
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("t (s)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=7)
    dcm = report["dcm_error_second_step_m"]
    axes[0].set_title(
        f"LC-KMP, Task 2 ({robot.name}): DCM inside its capture region "
        f"(verified: {report['verified']}, worst violation {report['violation_max_dense']:.1e})\n"
        f"DCM error over the 2nd step: max x {dcm['max'][0]:.3f} y {dcm['max'][1]:.3f} m, "
        f"mean x {dcm['mean'][0]:.3f} y {dcm['mean'][1]:.3f} m",
        fontsize=9,
    )
    fig.savefig(args.out, dpi=150)
    inside = np.all((s["dcm"] >= s["dcm_lo"] - 1e-6) & (s["dcm"] <= s["dcm_hi"] + 1e-6))
    print(
        f"wrote {args.out}: DCM inside its bounds at all {len(t)} samples: {bool(inside)}; "
        f"final CoM speed {np.linalg.norm(s['com_vel'][-1]):.1e} m/s"
    )


if __name__ == "__main__":
    main()
