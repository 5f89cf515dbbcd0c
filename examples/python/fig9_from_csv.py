#!/usr/bin/env python3
"""Redraw the paper's Fig. 9 (DCM profiles inside the capture regions of each phase) from
the files of `safegait plan --out DIR` alone: `plan.csv` and `support.csv`.

    safegait plan --task task2 --out out
    python3 examples/python/fig9_from_csv.py out            # writes out/fig9_from_csv.png

Needs Matplotlib (and NumPy, which it brings). Reads the CSV files with the standard
library: every file starts with a `# units: ...` line, then the header; pandas reads them
as `pandas.read_csv(path, comment="#")`. Columns used (docs/outputs.md):

- plan.csv: t (s), cx, cy (m), dcx, dcy (m/s), dcm_x, dcm_y (m, the true DCM of eq. 9 with
  the omega of eq. 8), phase, dcm_x_lo, dcm_x_hi, dcm_y_lo, dcm_y_hi (m, the capture region
  of the phase, eqs. 19-22), omega_lo, omega_hi (1/s, eq. 24), support_id;
- support.csv: support_id, phase, vertex, x, y (m): the support polygon of every phase.
"""

import csv
import sys
from collections import OrderedDict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PHASE_NAMES = {"ds1": "1st DS", "ss1": "1st SS", "ds2": "2nd DS", "ss2": "2nd SS"}
# The project's colours (Okabe-Ito): DCM amber, bounds purple / red, support khaki.
DCM, LOWER, UPPER, SUPPORT, GREY = "#de8f05", "#563c96", "#aa283c", "#967832", "#787878"


def read(path):
    """Rows of a house-format CSV file as dicts (comment lines skipped)."""
    with open(path, newline="") as f:
        lines = [line for line in f if not line.lstrip().startswith("#")]
    return list(csv.DictReader(lines))


def main(out_dir):
    out_dir = Path(out_dir)
    plan = read(out_dir / "plan.csv")
    support = read(out_dir / "support.csv")
    num = lambda rows, key: [float(r[key]) for r in rows]  # noqa: E731

    # Samples grouped by phase, in order: the bounds are continuous within a phase and
    # jump between phases.
    phases = OrderedDict()
    for r in plan:
        phases.setdefault(r["phase"], []).append(r)

    fig, axes = plt.subplots(1, 3, figsize=(17, 5.2), gridspec_kw={"width_ratios": [1, 1, 0.8]})
    for ax, a in zip(axes[:2], ("x", "y")):
        for name, rows in phases.items():
            t = num(rows, "t")
            if name.startswith("ds"):
                ax.axvspan(t[0], t[-1], color=GREY, alpha=0.12, lw=0)
            ax.text(
                0.5 * (t[0] + t[-1]),
                1.0,
                PHASE_NAMES.get(name, name),
                transform=ax.get_xaxis_transform(),
                ha="center",
                va="bottom",
                fontsize=9,
            )
            first = name == next(iter(phases))
            ax.plot(
                t,
                num(rows, f"dcm_{a}_lo"),
                color=LOWER,
                lw=2,
                label="lower capture bound (eqs. 19-22)" if first else None,
            )
            ax.plot(
                t,
                num(rows, f"dcm_{a}_hi"),
                color=UPPER,
                lw=2,
                label="upper capture bound (eqs. 19-22)" if first else None,
            )
            # The DCM over the omega bounds (eq. 11): c + dc / omega for omega_hi .. omega_lo.
            c, dc = num(rows, f"c{a}"), num(rows, f"dc{a}")
            lo = [ci + di / float(r["omega_hi"]) for ci, di, r in zip(c, dc, rows)]
            hi = [ci + di / float(r["omega_lo"]) for ci, di, r in zip(c, dc, rows)]
            ax.fill_between(
                t,
                [min(p, q) for p, q in zip(lo, hi)],
                [max(p, q) for p, q in zip(lo, hi)],
                color=DCM,
                alpha=0.25,
                lw=0,
                label="ξ between the ω bounds (eq. 11)" if first else None,
            )
        ax.plot(
            num(plan, "t"),
            num(plan, f"dcm_{a}"),
            color=DCM,
            lw=2.2,
            label="true DCM ξ (ω of eq. 8)",
        )
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"ξ_{a} (m)")
        ax.set_xlim(0, float(plan[-1]["t"]))
        ax.grid(alpha=0.3)
        ax.set_title(f"DCM {a} and capture region", pad=16)

    # Top view: the DCM path over the support polygon of each phase (support.csv).
    ax = axes[2]
    polys = OrderedDict()
    for r in support:
        polys.setdefault((r["support_id"], r["phase"]), []).append((float(r["x"]), float(r["y"])))
    for (_sid, name), pts in polys.items():
        xs, ys = zip(*(pts + pts[:1]))
        ls = "--" if name.startswith("ds") else "-"
        ax.plot(xs, ys, ls, color=SUPPORT, lw=1.2)
        if not name.startswith("ds"):
            ax.fill(xs, ys, color=SUPPORT, alpha=0.15, lw=0)
            ax.text(
                sum(xs[:-1]) / len(pts),
                max(ys) + 0.01,
                PHASE_NAMES.get(name, name),
                ha="center",
                va="bottom",
                fontsize=9,
            )
    ax.plot(num(plan, "dcm_x"), num(plan, "dcm_y"), color=DCM, lw=2)
    ax.plot(num(plan, "cx"), num(plan, "cy"), color="#0072b2", lw=1.2, label="CoM")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.set_title("Top view: DCM and the support polygons", pad=16)

    handles, labels = axes[0].get_legend_handles_labels()
    h2, l2 = axes[2].get_legend_handles_labels()
    fig.legend(
        handles + h2,
        labels + l2,
        loc="upper center",
        ncol=5,
        frameon=False,
        bbox_to_anchor=(0.5, 0.995),
    )
    fig.suptitle(
        "DCM profiles generated by LC-KMP — cf. Fig. 9 (redrawn from plan.csv and support.csv)",
        y=1.06,
        fontsize=14,
        fontweight="bold",
    )
    fig.tight_layout()
    png = out_dir / "fig9_from_csv.png"
    fig.savefig(png, dpi=110, bbox_inches="tight")
    print(f"wrote {png}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
