"""SVG plots of a whole-body walk (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .measure import patch_corners
from .model import SIDES

if TYPE_CHECKING:  # pragma: no cover
    from .run import WalkResult


def _col(result: "WalkResult", name: str) -> np.ndarray:
    from .run import TRAJECTORY_COLUMNS

    return result.rows[:, TRAJECTORY_COLUMNS.index(name)]


def write_plots(result: "WalkResult", out: Path, png: bool = False) -> list[Path]:
    """The SVG plots (and PNG copies at 100 dpi with `png`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = _col(result, "t")
    name = result.summary.get("scenario", "")
    written: list[Path] = []

    # CoM x, y, z measured vs plan
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for ax, a in zip(axes, "xyz"):
        ax.plot(t, _col(result, f"ref_c{a}"), "k--", lw=1.2, label="plan (reference)")
        ax.plot(t, _col(result, f"c{a}"), "C0", lw=1.0, label="G1 measured")
        ax.set_ylabel(f"CoM {a} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left")
    axes[0].set_title(f"{name}: CoM of the G1 (MuJoCo) against safegait's plan")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    p = out / "mujoco_com.svg"
    fig.savefig(p)
    if png:
        fig.savefig(p.with_suffix(".png"), dpi=100)
    plt.close(fig)
    written.append(p)

    # DCM with the plan's bounds
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, a in zip(axes, "xy"):
        ax.fill_between(
            t,
            _col(result, f"dcm_{a}_lo"),
            _col(result, f"dcm_{a}_hi"),
            color="0.85",
            label="plan bounds (19-22)",
        )
        ax.plot(t, _col(result, f"dcm_ref_{a}"), "k--", lw=1.2, label="plan")
        ax.plot(t, _col(result, f"dcm_{a}"), "C3", lw=1.0, label="G1 measured")
        ax.set_ylabel(f"DCM {a} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left")
    axes[0].set_title(f"{name}: DCM xi = c + dc/omega")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    p = out / "mujoco_dcm.svg"
    fig.savefig(p)
    if png:
        fig.savefig(p.with_suffix(".png"), dpi=100)
    plt.close(fig)
    written.append(p)

    # CoP vs feet
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, a in zip(axes, "xy"):
        for s, colr in zip(SIDES, ("C2", "C1")):
            pos = _col(result, f"{s}_{a}").copy()
            pos[_col(result, f"{s}_contact") < 0.5] = np.nan
            ax.plot(t, pos, colr, lw=3, alpha=0.35, label=f"{s} sole (in contact)")
        ax.plot(t, _col(result, f"cop_ref_{a}"), "k--", lw=1.0, label="plan CoP")
        ax.plot(t, _col(result, f"cop_{a}"), "C0", lw=0.8, label="G1 CoP (contact forces)")
        ax.set_ylabel(f"CoP {a} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8)
    axes[0].set_title(f"{name}: CoP from the MuJoCo contact forces")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    p = out / "mujoco_cop.svg"
    fig.savefig(p)
    if png:
        fig.savefig(p.with_suffix(".png"), dpi=100)
    plt.close(fig)
    written.append(p)

    # top view
    fig, ax = plt.subplots(figsize=(10, 4))
    patch = tuple(result.summary["foot_patch_m"][k] for k in ("x_min", "x_max", "y_min", "y_max"))
    for x, y, z, side in result.footholds:
        s = side if side in SIDES else "left"
        cs = patch_corners(np.array([x, y, z]), 0.0, patch, s)
        cs = np.vstack([cs, cs[:1]])
        ax.plot(cs[:, 0], cs[:, 1], "0.4", lw=0.8)
    for b in result.terrain:
        x0, x1 = b.center[0] - b.half_size[0], b.center[0] + b.half_size[0]
        y0, y1 = b.center[1] - b.half_size[1], b.center[1] + b.half_size[1]
        ax.fill([x0, x1, x1, x0], [y0, y0, y1, y1], color="0.9", zorder=0)
    ax.plot(_col(result, "ref_cx"), _col(result, "ref_cy"), "k--", lw=1.0, label="plan CoM")
    ax.plot(_col(result, "cx"), _col(result, "cy"), "C0", lw=1.0, label="G1 CoM")
    ax.plot(_col(result, "dcm_x"), _col(result, "dcm_y"), "C3", lw=0.7, label="G1 DCM")
    ax.plot(_col(result, "cop_x"), _col(result, "cop_y"), "C2", lw=0.5, alpha=0.7, label="G1 CoP")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, ncol=4)
    ax.set_title(f"{name}: top view (sole patches of robots/g1.toml)")
    fig.tight_layout()
    p = out / "mujoco_top.svg"
    fig.savefig(p)
    if png:
        fig.savefig(p.with_suffix(".png"), dpi=100)
    plt.close(fig)
    written.append(p)
    return written
