"""The Unitree G1 (29 DoF) of the PyPI package `example-robot-data` in MuJoCo.

The URDF is read at run time from the installed package (nothing is vendored): its
`package://` mesh paths are rewritten to absolute paths, a `<mujoco><compiler
strippath="false"/></mujoco>` element keeps them, and the result is edited with
`mujoco.MjSpec`: a free joint on the pelvis, one torque actuator per joint limited to the
URDF `effort`, a rotor armature per joint, contact spheres on the soles (the URDF's own
four spheres per foot), a floor and the terrain boxes of a scenario.

Conventions used by the rest of the package:

* a *foothold* is the point of the ground under the ankle-roll joint, the sole frame
  (`left_sole` / `right_sole` sites) sits there: 3.5 cm below the ankle-roll link origin
  (sphere centres at z = -0.03 with radius 0.005);
* the four sole contact points in the sole frame are `SOLE_POINTS` (heel at x = -0.05,
  toe at x = +0.12).
"""

from __future__ import annotations

import importlib.metadata as metadata
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import mujoco
import numpy as np

URDF_RELATIVE = "g1_description/urdf/g1_29dof_rev_1_0.urdf"
SIDES = ("left", "right")
FOOT_BODY = {"left": "left_ankle_roll_link", "right": "right_ankle_roll_link"}
# Sole contact points in the sole frame (URDF sphere centres shifted down by their
# 5 mm radius): heel left/right, toe left/right.
SOLE_OFFSET_Z = -0.035
SOLE_POINTS = np.array(
    [
        [-0.05, 0.025, 0.0],
        [-0.05, -0.025, 0.0],
        [0.12, 0.03, 0.0],
        [0.12, -0.03, 0.0],
    ]
)
# Rotor inertia added to every joint (kg m^2): the URDF has none, the real actuators have
# some; values of the order of the G1's published MJCF models (not a measured figure).
ARMATURE = {
    "hip": 0.02,
    "knee": 0.04,
    "ankle": 0.01,
    "waist": 0.02,
    "shoulder": 0.01,
    "elbow": 0.01,
    "wrist": 0.005,
}
JOINT_DAMPING = 0.05  # N m s / rad, every joint (numerical damping only)
FOOT_FRICTION = 0.8  # MuJoCo friction of sole and terrain (the planner assumes 0.6)
TERRAIN_RGBA = (0.55, 0.5, 0.45, 1.0)


@dataclass(frozen=True)
class TerrainBox:
    """An axis-aligned box of terrain: centre and half sizes (m)."""

    center: tuple[float, float, float]
    half_size: tuple[float, float, float]

    @property
    def top(self) -> float:
        return self.center[2] + self.half_size[2]


@dataclass
class G1:
    """A compiled G1 model and the indices the controller needs."""

    model: mujoco.MjModel
    urdf_path: Path
    joint_names: list[str]
    effort: np.ndarray  # per actuated joint, N m
    qpos_adr: np.ndarray  # qpos index of each actuated joint
    dof_adr: np.ndarray  # dof index of each actuated joint
    foot_body: dict[str, int]
    sole_site: dict[str, int]
    pelvis_body: int
    torso_body: int
    foot_geoms: dict[str, list[int]]
    floor_geoms: list[int] = field(default_factory=list)
    mass: float = 0.0

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    @property
    def nu(self) -> int:
        return int(self.model.nu)

    def foot_of_geom(self, geom: int) -> str | None:
        for side, geoms in self.foot_geoms.items():
            if geom in geoms:
                return side
        return None


def robots_dir() -> Path:
    """`.../share/example-robot-data/robots` of the installed `example-robot-data`."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as e:  # pragma: no cover - install problem
        raise RuntimeError(
            "the PyPI package `example-robot-data` is not installed "
            "(pip install example-robot-data)"
        ) from e
    root = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not (root / URDF_RELATIVE).is_file():  # pragma: no cover - install problem
        raise RuntimeError(f"{root / URDF_RELATIVE} not found in example-robot-data")
    return root


def g1_urdf_path() -> Path:
    return robots_dir() / URDF_RELATIVE


def urdf_efforts(urdf_text: str) -> dict[str, float]:
    """`effort` of every revolute joint of a URDF."""
    tree = ET.fromstring(urdf_text)
    out: dict[str, float] = {}
    for j in tree.iter("joint"):
        lim = j.find("limit")
        if j.get("type") in ("revolute", "continuous", "prismatic") and lim is not None:
            out[str(j.get("name"))] = float(lim.get("effort", "0"))
    return out


def mujoco_urdf_text(urdf_path: Path) -> str:
    """The URDF text with absolute mesh paths and a MuJoCo compiler element."""
    text = urdf_path.read_text()
    root = robots_dir()
    text = text.replace("package://example-robot-data/robots/", f"{root}/")
    if "package://" in text:
        raise RuntimeError(f"unresolved package:// path left in {urdf_path}")
    compiler = (
        '<mujoco><compiler strippath="false" discardvisual="false" '
        'fusestatic="false" balanceinertia="true"/></mujoco>'
    )
    text, n = re.subn(r"(<robot\b[^>]*>)", r"\1\n  " + compiler, text, count=1)
    if n != 1:
        raise RuntimeError(f"no <robot> element in {urdf_path}")
    return text


def _armature(joint: str) -> float:
    for key, value in ARMATURE.items():
        if key in joint:
            return value
    return 0.01


def build_spec(
    terrain: Sequence[TerrainBox] = (),
    timestep: float = 0.001,
    friction: float = FOOT_FRICTION,
) -> tuple[mujoco.MjSpec, Path, dict[str, float]]:
    """MjSpec of the G1 on a floor with the given terrain boxes."""
    urdf_path = g1_urdf_path()
    text = mujoco_urdf_text(urdf_path)
    efforts = urdf_efforts(text)
    spec = mujoco.MjSpec.from_string(text)
    spec.modelname = "g1_safegait"
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON

    pelvis = spec.body("pelvis")
    pelvis.add_freejoint(name="floating_base")

    # Contacts: terrain (contype 1, conaffinity 1) against robot collision geoms
    # (contype 1, conaffinity 0): robot-terrain only, no self-collision.
    for g in spec.geoms:
        if g.contype == 0 and g.conaffinity == 0:
            continue  # visual
        g.contype = 1
        g.conaffinity = 0
        g.condim = 3
        g.friction = np.array([friction, 0.005, 0.0001])
        g.solref = np.array([0.004, 1.0])
    for side in SIDES:
        foot = spec.body(FOOT_BODY[side])
        foot.add_site(
            name=f"{side}_sole",
            pos=np.array([0.0, 0.0, SOLE_OFFSET_Z]),
            size=np.array([0.005, 0.005, 0.005]),
            rgba=np.array([1.0, 0.2, 0.2, 0.0]),
        )

    for j in spec.joints:
        if j.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        j.armature = _armature(j.name)
        j.damping = np.array([JOINT_DAMPING, 0.0, 0.0])
        act = spec.add_actuator(name=f"{j.name}_motor", target=j.name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_motor()
        effort = efforts[j.name]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = np.array([-effort, effort])

    # Scene: floor, terrain, light, materials for rendering.
    spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=np.array([0.82, 0.84, 0.86]),
        rgb2=np.array([0.70, 0.72, 0.75]),
        width=300,
        height=300,
    )
    mat = spec.add_material(name="grid", texrepeat=np.array([8.0, 8.0]))
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=np.array([0.9, 0.93, 0.97]),
        rgb2=np.array([0.6, 0.7, 0.8]),
        width=64,
        height=64,
    )
    wb = spec.worldbody
    wb.add_light(
        name="sun",
        pos=np.array([0.0, -1.0, 3.0]),
        dir=np.array([0.2, 0.4, -1.0]),
        diffuse=np.array([0.8, 0.8, 0.8]),
        castshadow=True,
    ).type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    spec.visual.headlight.ambient = np.array([0.35, 0.35, 0.35])
    floor = wb.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=np.array([0.0, 0.0, 0.05]),
        material="grid",
    )
    floors = [floor]
    for i, box in enumerate(terrain):
        floors.append(
            wb.add_geom(
                name=f"terrain_{i}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=np.array(box.center),
                size=np.array(box.half_size),
                rgba=np.array(TERRAIN_RGBA),
            )
        )
    for g in floors:
        g.contype = 1
        g.conaffinity = 1
        g.condim = 3
        g.friction = np.array([friction, 0.005, 0.0001])
        g.solref = np.array([0.004, 1.0])
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    return spec, urdf_path, efforts


def load_g1(
    terrain: Sequence[TerrainBox] = (),
    timestep: float = 0.001,
    friction: float = FOOT_FRICTION,
) -> G1:
    """Compile the G1 on the given terrain and collect its indices."""
    spec, urdf_path, efforts = build_spec(terrain, timestep, friction)
    m = spec.compile()
    names: list[str] = []
    qadr: list[int] = []
    dadr: list[int] = []
    eff: list[float] = []
    for a in range(m.nu):
        jid = int(m.actuator_trnid[a, 0])
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, jid)
        names.append(name)
        qadr.append(int(m.jnt_qposadr[jid]))
        dadr.append(int(m.jnt_dofadr[jid]))
        eff.append(efforts[name])
    foot_body = {s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, FOOT_BODY[s]) for s in SIDES}
    foot_geoms = {
        s: [
            g for g in range(m.ngeom) if m.geom_bodyid[g] == foot_body[s] and m.geom_contype[g] != 0
        ]
        for s in SIDES
    }
    floor_geoms = [
        g for g in range(m.ngeom) if m.geom_bodyid[g] == 0 and m.geom_conaffinity[g] != 0
    ]
    g1 = G1(
        model=m,
        urdf_path=urdf_path,
        joint_names=names,
        effort=np.array(eff),
        qpos_adr=np.array(qadr),
        dof_adr=np.array(dadr),
        foot_body=foot_body,
        sole_site={s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{s}_sole") for s in SIDES},
        pelvis_body=mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pelvis"),
        torso_body=mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso_link"),
        foot_geoms=foot_geoms,
        floor_geoms=floor_geoms,
        mass=float(np.sum(m.body_mass)),
    )
    return g1
