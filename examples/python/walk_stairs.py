"""Walk the built-in ``stairs`` scenario and plot the CoM.

Walker2 climbs four 10 cm stairs in the VHIP simulation, replanning two steps at every step
cycle from the simulated state, and stops on the landing. Left: the side view (x, z) of the
simulated CoM, the plans' CoM and the footholds; right: the CoM's x, y, z against time with
the step cycles. From ``sg.walk("stairs")``'s 1 kHz trajectory.

    python examples/python/walk_stairs.py [--out walk_stairs.png] [--scenario stairs]
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import safegait as sg  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", default="walk_stairs.png", help="PNG file to write")
    ap.add_argument("--scenario", default="stairs", help="a built-in scenario, a file or TOML text")
    args = ap.parse_args()

    result = sg.walk(args.scenario)
    s, tr = result.summary, result.trajectory
    t, com, ref = tr["t"], tr["com"], tr["com_ref"]

    fig, (side, time_ax) = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    # Footholds: the feet's contact positions (each foot keeps its last contact).
    for foot, color in (("left_foot", "#3182bd"), ("right_foot", "#de2d26")):
        contact = tr[foot.replace("foot", "contact")]
        spots = np.unique(np.round(tr[foot][contact], 4), axis=0)
        side.scatter(
            spots[:, 0],
            spots[:, 2],
            marker="s",
            s=60,
            color=color,
            label=f"{foot.split('_')[0]} footholds",
        )
    side.plot(ref[:, 0], ref[:, 2], color="0.5", lw=3, alpha=0.6, label="planned CoM")
    side.plot(com[:, 0], com[:, 2], color="k", lw=1.2, label="simulated CoM")
    side.set_xlabel("x (m)")
    side.set_ylabel("z (m)")
    side.set_aspect("equal")
    side.grid(alpha=0.3)
    side.legend(loc="upper left", fontsize=8)
    side.set_title(f"{s['scenario']}: side view", fontsize=10)

    for k, (name, color) in enumerate(zip("xyz", ("#08519c", "#a50f15", "#006d2c"))):
        time_ax.plot(t, com[:, k], color=color, lw=1.4, label=f"c_{name}")
        time_ax.plot(t, ref[:, k], color=color, lw=3, alpha=0.3)
    starts = [p["start_s"] for p in s["plan_details"]]
    for x in starts:
        time_ax.axvline(x, color="0.6", lw=0.6, ls=":")
    if s.get("stop_time_s") is not None:
        time_ax.axvline(s["stop_time_s"], color="k", lw=1.0, ls="--", label="stopped")
    time_ax.set_xlabel("t (s)")
    time_ax.set_ylabel("CoM (m)")
    time_ax.grid(alpha=0.3)
    time_ax.legend(loc="center right", fontsize=8)
    outcome = "fell" if s["fell"] else ("stopped" if s["stopped"] else "did not stop")
    time_ax.set_title(
        f"{outcome}: {s['steps']} steps, {s['plans']} plans (median {s['plan_ms']['median']:.1f} ms), "
        f"worst violation {s['violation_max_dense']:.1e}",
        fontsize=10,
    )
    fig.savefig(args.out, dpi=150)
    print(
        f"wrote {args.out}: {outcome} at t = {s.get('stop_time_s')} s, "
        f"final speed {s['final_speed_mps']:.1e} m/s"
    )


if __name__ == "__main__":
    main()
