"""The walk loop: the G1 in MuJoCo walks a safegait plan; CSV and JSON outputs.

Per 1 ms tick: the contact forces of the last step (CoP, per-foot loads), `mj_step1`
(kinematics, inertia, bias forces, contacts of the current state), measurements (CoM,
DCM), the contact state machine, the plan's reference, the whole-body QP, torques to the
actuators, `mj_step2` (constraint forces and integration).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np

from .contacts import SIDES, ContactStateMachine, swings_from_flags
from .measure import (
    contact_measure,
    convex_hull,
    dcm,
    distance_outside,
    patch_corners,
    tilt_deg,
)
from .model import G1, SOLE_POINTS, TerrainBox, load_g1
from .plan_source import (
    REPO_ROOT,
    BindingsPlanSource,
    CliWalkPlanSource,
    PlanSource,
    resolve_scenario,
)
from .wbc import Gains, TaskTargets, Weights, WholeBodyController, com_command, solve_stance_ik

# Robot-file foot patch (x_min, x_max, y_min, y_max), right foot, from robots/g1.toml.
DEFAULT_PATCH = (-0.05, 0.10, -0.025, 0.025)
X_HEEL = float(SOLE_POINTS[:, 0].min())
X_TOE = float(SOLE_POINTS[:, 0].max())

PELVIS_MIN_HEIGHT_M = 0.45  # fall: pelvis this close to the highest foothold under it
TILT_MAX_DEG = 45.0  # fall: pelvis or torso tilted beyond this
STOP_SPEED_MPS = 0.01  # stopped: CoM speed below this over the last STOP_WINDOW_S
STOP_WINDOW_S = 0.2
PUSH_DURATION_S = 0.01  # a scenario impulse is applied as a uniform force field this long
HOLD_MIN_FORCE_N = 20.0  # after the plan: each foot on the ground carries at least this
ACC_WINDOW_TICKS = 10  # measured CoM acceleration at a replan: mean over the last 10 ms

TRAJECTORY_COLUMNS = (
    "t,cycle,phase,cx,cy,cz,dcx,dcy,dcz,ddcx,ddcy,ddcz,"
    "ref_cx,ref_cy,ref_cz,dcm_x,dcm_y,dcm_ref_x,dcm_ref_y,dcm_x_lo,dcm_x_hi,dcm_y_lo,dcm_y_hi,"
    "cop_x,cop_y,cop_ref_x,cop_ref_y,support_z,omega,"
    "left_x,left_y,left_z,left_contact,right_x,right_y,right_z,right_contact,"
    "ref_dcx,ref_dcy,ref_dcz,ref_ddcx,ref_ddcy,ref_ddcz,"
    "plan_left_contact,plan_right_contact,left_stance,right_stance,left_fz,right_fz,"
    "cop_outside_m,pelvis_z,torso_tilt_deg,controller_ms,qp_status,controller_cpu_ms"
).split(",")


@dataclass
class WalkConfig:
    preroll_s: float = 0.5  # standing before the plan starts (t < 0)
    hold_s: float = 1.5  # after the last plan ends
    clearance_m: float = 0.05  # swing apex above the highest terrain under the path
    closing_width_m: float | None = None  # default: the plan's initial foot width
    solver: str = "quadprog"
    mu: float = 0.6
    patch: tuple[float, float, float, float] = DEFAULT_PATCH
    gains: Gains = field(default_factory=Gains)
    weights: Weights = field(default_factory=Weights)
    max_steps: int | None = None  # stop the walk after this many touchdowns (tests)
    record_frames: int = 8
    push_override: list[dict] | None = None  # replaces the plan's pushes (push sweep)


def terrain_from_footholds(footholds: list[tuple[float, float, float, str]]) -> list[TerrainBox]:
    """Boxes under the raised footholds.

    Heights that never decrease along the walk make a staircase (full-width treads, each
    from its first foothold's heel to the next tread); otherwise one block per raised
    foothold (stepping stones), 0.12 m wide.
    """
    margin = 0.03
    zs = [f[2] for f in footholds]
    boxes: list[TerrainBox] = []
    if max(zs, default=0.0) <= 1e-6:
        return boxes
    monotonic = all(b >= a - 1e-9 for a, b in zip(zs, zs[1:]))
    if monotonic:
        levels = sorted({round(z, 6) for z in zs if z > 1e-6})
        starts = {
            lv: min(f[0] + X_HEEL - margin for f in footholds if abs(f[2] - lv) < 1e-6)
            for lv in levels
        }
        last_x = max(f[0] for f in footholds) + X_TOE + margin + 0.3
        for i, lv in enumerate(levels):
            x0 = starts[lv]
            x1 = starts[levels[i + 1]] if i + 1 < len(levels) else last_x
            boxes.append(TerrainBox(((x0 + x1) / 2, 0.0, lv / 2), ((x1 - x0) / 2, 0.4, lv / 2)))
        return boxes
    for x, y, z, _ in footholds:
        if z > 1e-6:
            x0, x1 = x + X_HEEL - margin, x + X_TOE + margin
            boxes.append(TerrainBox(((x0 + x1) / 2, y, z / 2), ((x1 - x0) / 2, 0.06, z / 2)))
    return boxes


def terrain_max_between(boxes: list[TerrainBox]) -> Callable[[np.ndarray, np.ndarray], float]:
    def f(p0: np.ndarray, p1: np.ndarray) -> float:
        x0 = min(p0[0], p1[0]) + X_HEEL - 0.02
        x1 = max(p0[0], p1[0]) + X_TOE + 0.02
        y0 = min(p0[1], p1[1]) - 0.04
        y1 = max(p0[1], p1[1]) + 0.04
        top = 0.0
        for b in boxes:
            if (
                b.center[0] + b.half_size[0] > x0
                and b.center[0] - b.half_size[0] < x1
                and b.center[1] + b.half_size[1] > y0
                and b.center[1] - b.half_size[1] < y1
            ):
                top = max(top, b.top)
        return top

    return f


@dataclass
class SourceConfig:
    """Which plans the G1 walks.

    `kind`: `bindings` (safegait's Python package, replanning from the measured state;
    the default) or `cli` (the plans of `safegait walk` around its VHIP). `formulation`
    replaces the scenario's; `generator` is `lc_kmp` or a baseline (`vanilla_lmpc`, ...);
    `replan=False` (bindings only) plans each cycle from the previous plan's state at T.
    """

    kind: str = "bindings"
    formulation: str | None = None
    generator: str = "lc_kmp"
    replan: bool = True
    vhip: bool = False  # bindings: also walk the scenario in safegait's VHIP (sg.walk)
    execute_unsafe: bool = False  # bindings: execute LC-KMP plans that fail the check


def make_plan_source(
    scenario: Path, plan_dir: Path | None = None, config: SourceConfig | None = None
) -> PlanSource:
    """The plan source of a walk."""
    sc = config or SourceConfig()
    if sc.kind == "cli":
        extra: list[str] = []
        if sc.formulation:
            extra += ["--formulation", sc.formulation]
        if sc.generator != "lc_kmp":
            extra += ["--generator", sc.generator]
        return CliWalkPlanSource(scenario, out_dir=plan_dir, run=True, extra=extra)
    if sc.kind != "bindings":
        raise ValueError(f"unknown plan source {sc.kind!r}: expected bindings or cli")
    return BindingsPlanSource(
        scenario,
        formulation=sc.formulation,
        generator=sc.generator,
        replan_from_measured=sc.replan,
        vhip=sc.vhip,
        execute_unsafe=sc.execute_unsafe,
    )


@dataclass
class WalkResult:
    summary: dict
    rows: np.ndarray
    qp_status: list[str]
    phases: list[str]
    frames_qpos: list[tuple[float, np.ndarray]]
    g1: G1
    footholds: list[tuple[float, float, float, str]]
    terrain: list[TerrainBox]


def walk(
    source: PlanSource,
    config: WalkConfig | None = None,
    scenario_name: str = "",
    progress: bool = False,
) -> WalkResult:
    cfg = config or WalkConfig()
    footholds = source.footholds()
    width = cfg.closing_width_m
    if width is None:
        width = abs(footholds[0][1] - footholds[1][1])
    t_plan, flags, feet_plan = source.contact_flags()  # type: ignore[attr-defined]
    swings = swings_from_flags(t_plan, flags, feet_plan, source.duration, width)
    closing = [s.target for s in swings if s.closing]
    all_feet = footholds + [(float(p[0]), float(p[1]), float(p[2]), "closing") for p in closing]
    terrain = terrain_from_footholds(all_feet)
    g1 = load_g1(terrain)
    m = g1.model
    d = mujoco.MjData(m)

    ref0 = source.reference(0.0)
    start_feet = {f[3]: np.array(f[:3]) for f in footholds[:2]}
    q0 = solve_stance_ik(g1, d, start_feet, ref0.com)
    # nominal posture: the same stance at the nominal height, CoM between the feet
    d_tmp = mujoco.MjData(m)
    mid = (start_feet["left"] + start_feet["right"]) / 2
    q_nom = solve_stance_ik(g1, d_tmp, start_feet, np.array([mid[0], mid[1], ref0.com[2]]))
    d.qpos[:] = q0
    d.qpos[2] += 0.0005
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)

    wbc = WholeBodyController(
        g1, q_nom, mu=cfg.mu, gains=cfg.gains, weights=cfg.weights, solver=cfg.solver
    )
    sm = ContactStateMachine(swings, clearance=cfg.clearance_m)
    sm.terrain_height = terrain_max_between(terrain)

    pushes = cfg.push_override
    if pushes is None:
        pushes = list(getattr(source, "walk", {}).get("pushes", []))
    push_forces = []
    for p in pushes:
        dv = np.array(list(p["delta_v_mps"]) + [0.0])[:3]
        push_forces.append((float(p["time_s"]), g1.mass * dv / PUSH_DURATION_S))

    dt = float(m.opt.timestep)
    n_pre = int(round(cfg.preroll_s / dt))
    t_end = source.duration + cfg.hold_s
    n_total = n_pre + int(round(t_end / dt)) + 1
    cols = {c: i for i, c in enumerate(TRAJECTORY_COLUMNS)}
    rows = np.full((n_total, len(TRAJECTORY_COLUMNS)), np.nan)
    phases: list[str] = []
    statuses: list[str] = []
    frames: list[tuple[float, np.ndarray]] = []
    frame_times = (
        list(np.linspace(0.0, t_end, max(cfg.record_frames, 0))) if cfg.record_frames else []
    )
    cycle_starts = list(source.cycle_starts)
    next_cycle = 0
    jcom = np.zeros((3, m.nv))
    fell = False
    fall_reason: str | None = None
    fall_time: float | None = None
    touchdowns = 0
    ctrl_ms: list[float] = []
    prev_dc = np.zeros(3)
    n_done = 0
    wall0 = time.perf_counter()
    plane_z = ref0.support.support_z
    for k in range(n_total):
        t = (k - n_pre) * dt
        # The contact forces of the last step, read before mj_step1: mj_step1 recomputes
        # the contacts, and MuJoCo's efc_force matches the new contact list only after
        # mj_step2 (read after mj_step1, a tick whose contact set changed gets stale forces).
        cm = contact_measure(g1, d, plane_z)
        mujoco.mj_step1(m, d)
        c, dc = wbc.com_state(d)
        # A cycle starts (mid double support): replan from the measured [c, dc, ddc], the
        # acceleration as the mean over the last ACC_WINDOW_TICKS ticks.
        while next_cycle < len(cycle_starts) and t >= cycle_starts[next_cycle] - 1e-9:
            w = min(k, ACC_WINDOW_TICKS)
            past = rows[k - w, cols["dcx"] : cols["dcx"] + 3] if w > 0 else dc
            ddc_meas = (dc - past) / (max(w, 1) * dt)
            source.replan(t, np.concatenate([c, dc, ddc_meas]))
            next_cycle += 1
        if t >= 0.0:
            ref = source.reference(t)
        else:
            ref = source.reference(0.0)
            ref = type(ref)(ref.com, np.zeros(3), np.zeros(3), ref.com[:2].copy(), ref.support)
        sup = ref.support
        plane_z = sup.support_z
        sole = {s: d.site_xpos[g1.sole_site[s]].copy() for s in SIDES}
        if t >= 0.0:
            n_before = len(sm.events)
            sm.update(t, cm.fz, sole)
            touchdowns += sum(1 for e in sm.events[n_before:] if e[2].startswith("touchdown"))
        omega = sup.omega if sup.omega > 0 else math.sqrt(9.81 / max(c[2] - sup.support_z, 0.3))
        a_com = com_command(cfg.gains, c, dc, ref.com, ref.com_vel, ref.com_acc, ref.dcm, omega)
        stance = sm.stance_sides()
        swing_targets = {}
        for s in SIDES:
            tgt = sm.swing_target(s, t)
            if tgt is not None:
                swing_targets[s] = tgt
        targets = TaskTargets(
            com_acc=a_com,
            stance=stance,
            fz_max={s: sm.fz_max(s, max(t, 0.0)) for s in stance},
            swing=swing_targets,
            yaw=0.0,
            fz_min=(
                {s: HOLD_MIN_FORCE_N for s in stance if sm.fz_max(s, t) >= sm.full_force_n}
                if t > source.duration and len(stance) == 2
                else {}
            ),
        )
        info = wbc.solve(d, targets)
        ctrl_ms.append(info.ms)
        d.ctrl[:] = info.tau
        d.qfrc_applied[:] = 0.0
        for tp, force in push_forces:
            if tp <= t < tp + PUSH_DURATION_S - 1e-9:
                mujoco.mj_jacSubtreeCom(m, d, jcom, 0)
                d.qfrc_applied[:] += jcom.T @ force
        mujoco.mj_step2(m, d)
        ddc = (dc - prev_dc) / dt if k > 0 else np.zeros(3)
        prev_dc = dc

        # --- log
        xi = dcm(c, dc, omega)
        row = rows[k]
        row[cols["t"]] = t
        row[cols["cycle"]] = sup.cycle if t >= 0 else -1
        phases.append(sup.phase if t >= 0 else "preroll")
        row[cols["cx"] : cols["cx"] + 3] = c
        row[cols["dcx"] : cols["dcx"] + 3] = dc
        row[cols["ddcx"] : cols["ddcx"] + 3] = ddc
        row[cols["ref_cx"] : cols["ref_cx"] + 3] = ref.com
        row[cols["ref_dcx"] : cols["ref_dcx"] + 3] = ref.com_vel
        row[cols["ref_ddcx"] : cols["ref_ddcx"] + 3] = ref.com_acc
        row[cols["dcm_x"] : cols["dcm_x"] + 2] = xi
        row[cols["dcm_ref_x"] : cols["dcm_ref_x"] + 2] = ref.dcm
        row[cols["dcm_x_lo"] : cols["dcm_x_lo"] + 4] = sup.dcm_bounds
        if cm.cop is not None:
            row[cols["cop_x"] : cols["cop_x"] + 2] = cm.cop
        row[cols["cop_ref_x"] : cols["cop_ref_x"] + 2] = sup.cop_ref
        row[cols["support_z"]] = sup.support_z
        row[cols["omega"]] = omega
        in_contact = {s: cm.fz[s] > 5.0 for s in SIDES}
        for s in SIDES:
            row[cols[f"{s}_x"] : cols[f"{s}_x"] + 3] = sole[s]
            row[cols[f"{s}_contact"]] = float(in_contact[s])
            row[cols[f"plan_{s}_contact"]] = float(sup.contact[s])
            row[cols[f"{s}_stance"]] = float(sm.feet[s].stance)
            row[cols[f"{s}_fz"]] = cm.fz[s]
        if cm.cop is not None:
            corners = [patch_corners(sole[s], 0.0, cfg.patch, s) for s in SIDES if in_contact[s]]
            if corners:
                row[cols["cop_outside_m"]] = distance_outside(
                    cm.cop, convex_hull(np.vstack(corners))
                )
        row[cols["pelvis_z"]] = d.xpos[g1.pelvis_body][2]
        tilt = max(tilt_deg(d, g1.torso_body), tilt_deg(d, g1.pelvis_body))
        row[cols["torso_tilt_deg"]] = tilt
        row[cols["controller_ms"]] = info.ms
        row[cols["controller_cpu_ms"]] = info.cpu_ms
        statuses.append(info.status)
        n_done = k + 1
        while frame_times and t >= frame_times[0] - 1e-9:
            frames.append((t, d.qpos.copy()))
            frame_times.pop(0)

        # --- fall
        px, py = d.xpos[g1.pelvis_body][:2]
        ground = max(
            [
                b.top
                for b in terrain
                if abs(b.center[0] - px) <= b.half_size[0]
                and abs(b.center[1] - py) <= b.half_size[1]
            ]
            + [0.0]
        )
        if d.xpos[g1.pelvis_body][2] - ground < PELVIS_MIN_HEIGHT_M:
            fall_reason = f"pelvis {d.xpos[g1.pelvis_body][2]:.3f} m, below {PELVIS_MIN_HEIGHT_M} m over the terrain"
        elif tilt > TILT_MAX_DEG:
            fall_reason = f"torso or pelvis tilted {tilt:.1f} deg"
        elif cm.other_contact is not None:
            fall_reason = f"{cm.other_contact} touches the terrain"
        if fall_reason is not None:
            fell = True
            fall_time = t
            if cfg.record_frames:
                frames.append((t, d.qpos.copy()))  # the strip ends with the fall
            break
        if progress and k % 1000 == 0:
            print(
                f"  t = {t:6.3f} s  com error {np.linalg.norm(c - ref.com):.4f} m  controller {np.median(ctrl_ms[-1000:]):.2f} ms",
                flush=True,
            )
        if cfg.max_steps is not None and touchdowns >= cfg.max_steps and t >= 0:
            break
    rows = rows[:n_done]
    wall = time.perf_counter() - wall0
    summary = summarize(
        rows,
        phases,
        statuses,
        cols,
        source,
        cfg,
        fell,
        fall_reason,
        fall_time,
        touchdowns,
        ctrl_ms,
        wall,
        scenario_name,
        g1,
        sm,
    )
    return WalkResult(summary, rows, statuses, phases, frames, g1, footholds, terrain)


def summarize(
    rows: np.ndarray,
    phases: list[str],
    statuses: list[str],
    cols: dict[str, int],
    source: PlanSource,
    cfg: WalkConfig,
    fell: bool,
    fall_reason: str | None,
    fall_time: float | None,
    touchdowns: int,
    ctrl_ms: list[float],
    wall: float,
    scenario_name: str,
    g1: G1,
    sm: ContactStateMachine,
) -> dict:
    t = rows[:, cols["t"]]
    walk_rows = t >= 0.0
    c = rows[:, cols["cx"] : cols["cx"] + 3]
    cref = rows[:, cols["ref_cx"] : cols["ref_cx"] + 3]
    err = np.linalg.norm(c - cref, axis=1)[walk_rows]
    err_xy = np.linalg.norm((c - cref)[:, :2], axis=1)[walk_rows]
    speed = np.linalg.norm(rows[:, cols["dcx"] : cols["dcx"] + 3], axis=1)
    outside = rows[:, cols["cop_outside_m"]][walk_rows]
    outside = outside[~np.isnan(outside)]
    last = rows[-1]
    xi = last[cols["dcm_x"] : cols["dcm_x"] + 2]
    xi_ref = last[cols["dcm_ref_x"] : cols["dcm_ref_x"] + 2]
    window = t >= t[-1] - STOP_WINDOW_S
    final_speed = float(speed[-1])
    both = bool(last[cols["left_contact"]] > 0.5 and last[cols["right_contact"]] > 0.5)
    corners = [
        patch_corners(last[cols[f"{s}_x"] : cols[f"{s}_x"] + 3], 0.0, cfg.patch, s)
        for s in SIDES
        if last[cols[f"{s}_contact"]] > 0.5
    ]
    dcm_out = distance_outside(xi, convex_hull(np.vstack(corners))) if corners else float("inf")
    reached_end = bool(t[-1] >= source.duration + cfg.hold_s - 1e-6)
    stopped = bool(
        not fell
        and reached_end
        and float(np.max(speed[window])) < STOP_SPEED_MPS
        and both
        and dcm_out <= 1e-9
    )
    walk_json = dict(getattr(source, "walk", {}))
    ms = np.array(ctrl_ms)
    cpu = rows[:, cols["controller_cpu_ms"]]
    vhip_keys = (
        "fell",
        "stopped",
        "final_speed_mps",
        "com_tracking_error_max_m",
        "cop_outside_support_max_m",
        "not_capturable",
        "plans",
        "steps",
        "duration_s",
        "stop_time_s",
    )
    ok_status = sum(1 for s in statuses if s == "ok")
    replanning = source.summary() if isinstance(source, BindingsPlanSource) else None
    if isinstance(walk_json.get("vhip"), dict):
        vhip = dict(walk_json["vhip"])  # the bindings source's own sg.walk
    elif isinstance(source, CliWalkPlanSource):
        vhip = {k: walk_json.get(k) for k in vhip_keys}  # the CLI walk the plans came from
    else:
        vhip = None
    return {
        "scenario": scenario_name or walk_json.get("scenario", ""),
        "robot": "g1",
        "simulator": f"mujoco {mujoco.__version__}",
        "plan_source": type(source).__name__,
        "formulation": walk_json.get("formulation"),
        "generator": walk_json.get("generator", "lc_kmp"),
        "replanning": replanning,
        "fell": fell,
        "fall_reason": fall_reason,
        "fall_time_s": fall_time,
        "stopped": stopped,
        "stopped_criteria": {
            "speed_max_last_s": STOP_WINDOW_S,
            "speed_max_mps": float(np.max(speed[window])),
            "both_feet_in_contact": both,
            "dcm_outside_support_m": dcm_out,
            "reached_end": reached_end,
        },
        "final_speed_mps": final_speed,
        "duration_s": float(t[-1]),
        "plan_duration_s": source.duration,
        "preroll_s": cfg.preroll_s,
        "hold_s": cfg.hold_s,
        "steps": touchdowns,
        "plans": walk_json.get("plans"),
        "not_capturable": (
            replanning["not_capturable"] if replanning else walk_json.get("not_capturable")
        ),
        "pushes": walk_json.get("pushes", []) if cfg.push_override is None else cfg.push_override,
        "mass_kg": g1.mass,
        "com_tracking_error_m": {
            "max": float(err.max()) if err.size else None,
            "rms": float(np.sqrt(np.mean(err**2))) if err.size else None,
            "max_xy": float(err_xy.max()) if err_xy.size else None,
        },
        "com_tracking_error_max_m": float(err.max()) if err.size else None,
        "cop_outside_foot_max_m": float(outside.max()) if outside.size else 0.0,
        "dcm_error_at_stop_m": float(np.linalg.norm(xi - xi_ref)),
        "controller_ms": {
            "median": float(np.median(ms)),
            "p99": float(np.percentile(ms, 99)),
            "max": float(ms.max()),
        },
        "controller_cpu_ms": {
            "median": float(np.median(cpu)),
            "p99": float(np.percentile(cpu, 99)),
            "max": float(cpu.max()),
        },
        "qp_solver": cfg.solver,
        "qp_fallbacks": len(statuses) - ok_status,
        "wall_s": wall,
        "contact_events": [{"t": round(e[0], 4), "foot": e[1], "event": e[2]} for e in sm.events],
        "foot_patch_m": dict(zip(("x_min", "x_max", "y_min", "y_max"), cfg.patch)),
        "gains": asdict(cfg.gains),
        "weights": asdict(cfg.weights),
        "vhip": vhip,
    }


def _json_default(o: object) -> object:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def _unit(name: str) -> str:
    """The unit of a trajectory.csv column, as in the units line of safegait's files."""
    if name in ("cycle", "phase", "qp_status") or name.endswith(("_contact", "_stance")):
        return "-"
    if name == "t":
        return "s"
    if name == "omega":
        return "1/s"
    if name.startswith(("ddc", "ref_ddc")):
        return "m/s^2"
    if name.startswith(("dc", "ref_dc")) and not name.startswith("dcm"):
        return "m/s"
    if name.endswith("_fz"):
        return "N"
    if name.endswith("_deg"):
        return "deg"
    if name.endswith("_ms"):
        return "ms"
    return "m"


def units_line(names: list[str] | tuple[str, ...], units: dict[str, str] | None = None) -> str:
    """`# units: t s, cx m, ...` (the first line of every CSV file safegait writes)."""
    units = units or {}
    return "# units: " + ", ".join(f"{n} {units.get(n) or _unit(n)}" for n in names) + "\n"


def write_outputs(result: WalkResult, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    cols = TRAJECTORY_COLUMNS
    with open(out / "trajectory.csv", "w") as f:
        f.write(units_line(cols))
        f.write(",".join(cols) + "\n")
        for k, row in enumerate(result.rows):
            parts = []
            for name, v in zip(cols, row):
                if name == "phase":
                    parts.append(result.phases[k])
                elif name == "qp_status":
                    parts.append(result.qp_status[k])
                elif name == "cycle":
                    parts.append(str(int(v)))
                elif name.endswith("_contact") or name.endswith("_stance"):
                    parts.append("true" if v else "false")
                elif name == "t":
                    parts.append(f"{v:.3f}")
                elif np.isnan(v):
                    parts.append("")
                else:
                    # as safegait writes it: a value that rounds to zero has no sign
                    parts.append(f"{v:.6f}".replace("-0.000000", "0.000000"))
            f.write(",".join(parts) + "\n")
    with open(out / "footsteps.csv", "w") as f:
        f.write(units_line(("index", "x", "y", "z", "side"), {"index": "-", "side": "-"}))
        f.write("index,x,y,z,side\n")
        for i, (x, y, z, s) in enumerate(result.footholds):
            f.write(f"{i},{x:.6f},{y:.6f},{z:.6f},{s}\n")
    (out / "walk.json").write_text(
        json.dumps(result.summary, indent=2, sort_keys=True, default=_json_default) + "\n"
    )


def run_scenario(
    scenario: str,
    out: Path | None,
    config: WalkConfig | None = None,
    plots: bool = True,
    frames: bool = True,
    progress: bool = False,
    plan_dir: Path | None = None,
    source_config: SourceConfig | None = None,
    png: bool = False,
) -> WalkResult:
    path = resolve_scenario(scenario)
    source = make_plan_source(path, plan_dir, source_config)
    cfg = config or WalkConfig()
    if not frames:
        cfg.record_frames = 0
    result = walk(source, cfg, scenario_name=path.stem, progress=progress)
    if out is not None:
        write_outputs(result, out)
        if plots:
            from .plots import write_plots

            write_plots(result, out, png=png)
        if frames and result.frames_qpos:
            from .render import render_strip

            msg = render_strip(result, out / "frames.png")
            if msg:
                print(msg)
    return result


__all__ = [
    "SourceConfig",
    "WalkConfig",
    "push_sweep",
    "WalkResult",
    "walk",
    "run_scenario",
    "write_outputs",
    "terrain_from_footholds",
    "make_plan_source",
    "REPO_ROOT",
]


def scenario_with_push(path: Path, impulse_ns: float, dest: Path) -> Path:
    """A copy of a scenario whose `[[push]]` impulses are `impulse_ns` (robot and demo
    paths made absolute so that the copy resolves them from anywhere)."""
    import re

    text = path.read_text()

    def absolute(match: "re.Match[str]") -> str:
        value = match.group(2)
        if value.endswith(".toml") or "/" in value:
            value = str((path.parent / value).resolve())
        return f'{match.group(1)}"{value}"'

    text = re.sub(r'^(robot\s*=\s*)"([^"]+)"', absolute, text, flags=re.M)
    text = re.sub(r'^(demos\s*=\s*)"([^"]+)"', absolute, text, flags=re.M)
    text, n = re.subn(
        r"^(impulse_Ns\s*=\s*)[-0-9.eE+]+", rf"\g<1>{impulse_ns:.6f}", text, flags=re.M
    )
    if n == 0:
        raise ValueError(f"{path}: no [[push]] impulse_Ns to vary")
    dest.write_text(text)
    return dest


PUSH_MODES = ("replan", "open_loop", "cli_closed_loop")


def push_sweep(
    scenario: str,
    upper_ns: float,
    tolerance_ns: float = 0.25,
    config: WalkConfig | None = None,
    progress: bool = False,
    mode: str = "replan",
    source: SourceConfig | None = None,
    time_s: float | None = None,
) -> dict:
    """Largest forward impulse at the sweep's push time that the G1 survives (does not fall
    and stops), by bisection on [0, upper_ns] as `safegait push-sweep` does for the VHIP.
    The scenario's own pushes are replaced by the trial push; its brake stays.

    Modes:

    - `replan`: the bindings plan source, replanning every cycle from the G1's measured
      state (the push reaches the plans through the measurement only);
    - `open_loop`: the bindings plan source without replanning (each cycle from the
      previous plan's state at T): only the controller's DCM feedback reacts;
    - `cli_closed_loop`: every trial re-plans with the CLI (`safegait walk` of the
      scenario with that push, plans around safegait's VHIP pushed alike); a trial also
      needs the VHIP to stop (the scenario must have a `[[push]]` to vary).

    `time_s`: the push time; default the scenario's first push, else mid single support of
    its middle cycle (`sg.Scenario.push_sweep_time_s`, as `safegait push-sweep`)."""
    import tempfile

    if mode not in PUSH_MODES:
        raise ValueError(f"unknown push-sweep mode {mode!r}: expected one of {PUSH_MODES}")
    path = resolve_scenario(scenario)
    src_cfg = source or SourceConfig()
    trials: list[dict] = []
    info = _sweep_push_info(path, time_s)

    def trial(j: float) -> bool:
        with tempfile.TemporaryDirectory(prefix="g1-push-") as tmp:
            cfg = config or WalkConfig()
            cfg.record_frames = 0
            push = {
                "time_s": info["time_s"],
                "impulse_Ns": j,
                "direction": "forward",
                "delta_v_mps": [j / info["mass_kg"], 0.0],
            }
            if mode == "cli_closed_loop":
                sc = scenario_with_push(path, j, Path(tmp) / path.name)
                plan_src = make_plan_source(sc, config=SourceConfig("cli", src_cfg.formulation))
                cfg.push_override = None
            else:
                cfg.push_override = [push]
                plan_src = make_plan_source(
                    path,
                    config=SourceConfig(
                        "bindings",
                        src_cfg.formulation,
                        src_cfg.generator,
                        replan=mode == "replan",
                        execute_unsafe=src_cfg.execute_unsafe,
                    ),
                )
            r = walk(plan_src, cfg, scenario_name=path.stem)
            s = r.summary
            plan_ok = True
            if mode == "cli_closed_loop":
                plan_ok = bool(not s["vhip"]["fell"] and s["vhip"]["stopped"])
            ok = bool(not s["fell"] and s["stopped"] and plan_ok)
            rp = s.get("replanning") or {}
            trials.append(
                {
                    "impulse_Ns": j,
                    "survived": ok,
                    "fell": s["fell"],
                    "fall_reason": s["fall_reason"],
                    "stopped": s["stopped"],
                    "plan_stopped": plan_ok,
                    "not_capturable": rp.get("not_capturable"),
                    "failed_replans": rp.get("failed_replans"),
                    "com_tracking_error_max_m": s["com_tracking_error_m"]["max"],
                }
            )
            if progress:
                why = s["fall_reason"] or (
                    "" if plan_ok else "the plan (VHIP) fell or did not stop"
                )
                if not ok and not why:
                    why = "did not stop"
                print(
                    f"  {mode} push {j:.3f} N s: {'survived' if ok else 'failed'} {why}", flush=True
                )
            return ok

    head = {
        "scenario": path.stem,
        "mode": mode,
        "generator": src_cfg.generator,
        "formulation": src_cfg.formulation,
        "time_s": info["time_s"],
        "direction": "forward",
    }
    lo, hi = 0.0, upper_ns
    if not trial(lo):
        return {**head, "fails_without_push": True, "trials": trials}
    while trial(hi):
        lo, hi = hi, 2.0 * hi
        if hi > 200.0:
            return {
                **head,
                "fails_without_push": False,
                "largest_survived_Ns": lo,
                "smallest_failed_Ns": None,
                "trials": trials,
            }
    while hi - lo > tolerance_ns:
        mid = 0.5 * (lo + hi)
        if trial(mid):
            lo = mid
        else:
            hi = mid
    return {
        **head,
        "fails_without_push": False,
        "largest_survived_Ns": lo,
        "smallest_failed_Ns": hi,
        "tolerance_Ns": tolerance_ns,
        "trials": trials,
    }


def _sweep_push_info(path: Path, time_s: float | None) -> dict:
    """The sweep's push time and the scenario's mass (from the scenario, via the package)."""
    from .plan_source import _import_safegait

    sc = _import_safegait().Scenario.load(str(path))
    if sc.mass_kg is None:
        raise ValueError(f"{path}: a push sweep needs mass_kg (impulses in N s)")
    return {
        "time_s": float(sc.push_sweep_time_s if time_s is None else time_s),
        "mass_kg": float(sc.mass_kg),
    }
