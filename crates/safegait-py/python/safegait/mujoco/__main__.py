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
    _source_args(w)
    w.add_argument(
        "--vhip",
        action="store_true",
        help="bindings source: also walk the scenario in safegait's VHIP (sg.walk) for walk.json",
    )
    w.add_argument("--no-frames", action="store_true")
    w.add_argument("--no-plots", action="store_true")
    w.add_argument("--png", action="store_true", help="also write the plots as PNG")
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
    p.add_argument(
        "--modes",
        default="replan,open_loop",
        help="comma-separated: replan (bindings, replanning from the measured state), "
        "open_loop (bindings, no replanning), cli_closed_loop (the CLI re-plans with the push "
        "around its VHIP); default replan,open_loop",
    )
    _source_args(p, sweep=True)
    p.add_argument("--out", type=Path, default=None, help="write push_sweep.json here")
    args = ap.parse_args(argv)

    from .plan_source import resolve_scenario, safegait_binary
    from .run import SourceConfig, WalkConfig, push_sweep, run_scenario

    if args.command == "walk":
        if args.plan_source == "cli" and not args.replan:
            ap.error("--no-replan applies to the bindings plan source")
        from safegait import SafegaitError

        try:
            r = run_scenario(
                args.scenario,
                args.out,
                WalkConfig(solver=args.solver),
                plots=not args.no_plots,
                frames=not args.no_frames,
                progress=not args.quiet and not args.json,
                plan_dir=args.plan_dir,
                png=args.png,
                source_config=SourceConfig(
                    args.plan_source,
                    args.formulation,
                    args.generator,
                    args.replan,
                    args.vhip,
                    args.execute_unsafe,
                ),
            )
        except SafegaitError as e:  # no plan to walk (e.g. the first plan is unsafe)
            print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
            return 2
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
                f"{s['controller_ms']['p99']:.2f} ms p99 (CPU time "
                f"{s['controller_cpu_ms']['median']:.2f} / {s['controller_cpu_ms']['p99']:.2f} ms) "
                f"-> {args.out}"
            )
            rp = s.get("replanning")
            if rp:
                print(
                    f"  {rp['generator']} ({rp['formulation']}): {rp['replans']} replans from the "
                    f"measured state, {rp['not_capturable']} not capturable, "
                    f"{rp['failed_replans']} failed, {rp['unverified_plans']} unverified plans, "
                    f"plan {rp['plan_ms']['median']:.2f} ms median"
                )
        return 0 if (not s["fell"] and s["stopped"]) else 3

    path = resolve_scenario(args.scenario)
    vhip = None
    upper = args.upper
    cmd = [str(safegait_binary()), "push-sweep", str(path), "--json", "--directions", "forward"]
    if args.formulation:
        cmd += ["--formulation", args.formulation]
    cmd += ["--generator", args.generator]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode == 0:
        vhip = json.loads(proc.stdout)
        fwd = vhip["directions"]["forward"]["closed_loop"]
        if upper is None:
            upper = float(fwd["smallest_failed_Ns"] or fwd["largest_survived_Ns"])
    else:
        print(f"safegait push-sweep (the VHIP) failed: {proc.stderr.strip()}", file=sys.stderr)
    if upper is None or upper <= 0.0:
        upper = 4.0
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    res: dict = {"direction": "forward", "upper_start_Ns": upper}
    src = SourceConfig(
        "bindings", args.formulation, args.generator, execute_unsafe=args.execute_unsafe
    )
    for mode in modes:
        res[mode] = push_sweep(
            args.scenario, upper, args.tolerance, progress=True, mode=mode, source=src
        )
    if vhip is None:
        res["vhip"] = {"error": proc.stderr.strip()}
    else:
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


def _source_args(p: argparse.ArgumentParser, sweep: bool = False) -> None:
    if not sweep:
        p.add_argument(
            "--plan-source",
            default="bindings",
            choices=["bindings", "cli"],
            help="bindings (default): safegait's Python package, replanning every cycle from "
            "the G1's measured CoM state; cli: the plans of `safegait walk` around its VHIP",
        )
    p.add_argument(
        "--formulation",
        default=None,
        choices=["safegait", "paper"],
        help="replace the scenario's formulation",
    )
    p.add_argument(
        "--generator",
        default="lc_kmp",
        help="lc_kmp (default) or a baseline: vanilla_lmpc, lmpc_safe, nmpc_sqp, lqr_dcm",
    )
    p.add_argument(
        "--execute-unsafe",
        action="store_true",
        help="bindings: execute LC-KMP plans that fail safegait's check (e.g. the paper's "
        "formulation on the G1) instead of refusing them; each is recorded",
    )
    if not sweep:
        p.add_argument(
            "--no-replan",
            dest="replan",
            action="store_false",
            help="bindings: plan each cycle from the previous plan's state at T (open loop)",
        )


if __name__ == "__main__":
    sys.exit(main())
