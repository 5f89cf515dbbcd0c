"""`python -m safegait.mujoco walk SCENARIO --robot g1 --out DIR` and `push-sweep`."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m safegait.mujoco", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    w = sub.add_parser("walk", help="the G1 walks a scenario's safegait plans in MuJoCo")
    w.add_argument(
        "scenario", help="scenario file or name (g1-flat, flat, ... -> scenarios/g1-*.toml)"
    )
    w.add_argument("--robot", default="g1", choices=["g1"])
    w.add_argument("--out", type=Path, required=True)
    w.add_argument("--solver", default="quadprog", choices=["quadprog", "proxsuite"])
    w.add_argument(
        "--plan-dir", type=Path, default=None, help="keep safegait walk's own output here"
    )
    w.add_argument("--no-frames", action="store_true")
    w.add_argument("--no-plots", action="store_true")
    w.add_argument("--json", action="store_true", help="print walk.json to stdout")
    w.add_argument("--quiet", action="store_true")
    p = sub.add_parser(
        "push-sweep", help="largest forward push at the scenario's push time the G1 survives"
    )
    p.add_argument("scenario")
    p.add_argument("--robot", default="g1", choices=["g1"])
    p.add_argument(
        "--upper",
        type=float,
        default=None,
        help="N s; default: the VHIP's closed-loop limit (safegait push-sweep)",
    )
    p.add_argument("--tolerance", type=float, default=0.25)
    p.add_argument("--out", type=Path, default=None, help="write push_sweep.json here")
    args = ap.parse_args(argv)

    from .plan_source import resolve_scenario, safegait_binary
    from .run import WalkConfig, push_sweep, run_scenario

    if args.command == "walk":
        r = run_scenario(
            args.scenario,
            args.out,
            WalkConfig(solver=args.solver),
            plots=not args.no_plots,
            frames=not args.no_frames,
            progress=not args.quiet and not args.json,
            plan_dir=args.plan_dir,
        )
        s = r.summary
        if args.json:
            print(json.dumps(s, indent=2, sort_keys=True, default=str))
        else:
            e = s["com_tracking_error_m"]
            print(
                f"{s['scenario']}: fell {s['fell']} ({s['fall_reason'] or '-'}), stopped {s['stopped']}, "
                f"steps {s['steps']}, CoM error max {e['max']:.4f} m rms {e['rms']:.4f} m, "
                f"CoP outside foot max {s['cop_outside_foot_max_m']:.4f} m, DCM error at stop "
                f"{s['dcm_error_at_stop_m']:.4f} m, controller {s['controller_ms']['median']:.2f} ms median "
                f"{s['controller_ms']['p99']:.2f} ms p99 -> {args.out}"
            )
        return 0 if (not s["fell"] and s["stopped"]) else 3

    path = resolve_scenario(args.scenario)
    vhip = None
    upper = args.upper
    proc = subprocess.run(
        [str(safegait_binary()), "push-sweep", str(path), "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode == 0:
        vhip = json.loads(proc.stdout)
        fwd = vhip["directions"]["forward"]["closed_loop"]
        if upper is None:
            upper = float(fwd["smallest_failed_Ns"] or fwd["largest_survived_Ns"])
    if upper is None:
        print(f"safegait push-sweep failed: {proc.stderr.strip()}", file=sys.stderr)
        return 2
    res = {"direction": "forward", "upper_start_Ns": upper}
    for mode in ("closed_loop", "open_loop"):
        res[mode] = push_sweep(args.scenario, upper, args.tolerance, progress=True, mode=mode)
    if vhip is not None:
        res["vhip"] = {
            "time_s": vhip.get("time_s"),
            "closed_loop_largest_survived_Ns": vhip["directions"]["forward"]["closed_loop"][
                "largest_survived_Ns"
            ],
            "open_loop_largest_survived_Ns": vhip["directions"]["forward"]["open_loop"][
                "largest_survived_Ns"
            ],
        }
    short = {
        k: ({a: b for a, b in v.items() if a != "trials"} if isinstance(v, dict) else v)
        for k, v in res.items()
    }
    print(json.dumps(short, indent=2))
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "push_sweep.json").write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
