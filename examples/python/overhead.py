"""The Python overhead of a warm replan, and the cost of sampling a plan at 1 kHz.

A warm Task 2 replan: one planner plans the paper's Task 2 again and again (each plan
warm-started from the previous one, as in a walk). For every replan this script takes the
wall time of the Python call ``planner.plan(...)`` and subtracts the time the Rust planner
measured for the same plan (``plan.report["timing_ms"]["plan"]``): what is left is the
binding's overhead (argument conversion, releasing and retaking the GIL, the planner's lock,
wrapping the result). Goal: a median of at most 20 microseconds.

    python examples/python/overhead.py [--replans 2000] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

import numpy as np
import safegait as sg


def measure(plan_call, replans: int) -> dict[str, float]:
    for _ in range(20):  # warm up: caches, the planner's buffers and warm rows
        plan_call()
    wall, rust = [], []
    for _ in range(replans):
        t0 = time.perf_counter_ns()
        plan = plan_call()
        t1 = time.perf_counter_ns()
        wall.append((t1 - t0) / 1e3)
        rust.append(plan.report["timing_ms"]["plan"] * 1e3)
    overhead = [w - r for w, r in zip(wall, rust)]
    return {
        "python_us_median": statistics.median(wall),
        "rust_us_median": statistics.median(rust),
        "overhead_us_median": statistics.median(overhead),
        "overhead_us_p90": float(np.percentile(overhead, 90)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--replans", type=int, default=2000, help="timed replans per variant")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()

    robot = sg.Robot.load("walker2")
    skill = sg.Skill.learn(robot)
    f = sg.Footholds.for_task("task2", robot)
    previous, current, nxt = f.previous, f.current, f.next
    p_list, c_list, n_list = (list(map(float, v)) for v in (previous, current, nxt))

    results: dict[str, Any] = {}
    planner = skill.planner()
    results["footholds_object"] = measure(lambda: planner.plan(f), args.replans)
    planner = skill.planner()
    results["numpy_arrays"] = measure(
        lambda: planner.plan(previous, current, nxt, support="right"), args.replans
    )
    planner = skill.planner()
    results["lists"] = measure(lambda: planner.plan(p_list, c_list, n_list), args.replans)

    plan = planner.plan(f)
    for _ in range(20):
        plan.sample()
    times = []
    for _ in range(max(200, args.replans // 4)):
        t0 = time.perf_counter_ns()
        s = plan.sample()
        times.append((time.perf_counter_ns() - t0) / 1e3)
    results["sample_1khz"] = {
        "samples": int(s["t"].shape[0]),
        "us_median": statistics.median(times),
        "us_p90": float(np.percentile(times, 90)),
    }
    times = []
    for _ in range(2000):
        t0 = time.perf_counter_ns()
        plan.eval(0.5)
        times.append((time.perf_counter_ns() - t0) / 1e3)
    results["eval_us_median"] = statistics.median(times)

    if args.json:
        print(json.dumps(results, indent=2))
        return
    print(f"warm Task 2 replans ({args.replans} per variant, median over replans):")
    for name, r in results.items():
        if name.startswith(("footholds", "numpy", "lists")):
            print(
                f"  {name:17s} Python {r['python_us_median']:8.1f} us  Rust {r['rust_us_median']:8.1f} us"
                f"  overhead {r['overhead_us_median']:5.1f} us (p90 {r['overhead_us_p90']:.1f})"
            )
    r = results["sample_1khz"]
    print(
        f"plan.sample() at 1 kHz ({r['samples']} samples): {r['us_median']:.0f} us median (p90 {r['us_p90']:.0f})"
    )
    print(f"plan.eval(t): {results['eval_us_median']:.2f} us median")


if __name__ == "__main__":
    main()
