"""Offscreen frame strip (PNG) of a whole-body walk.

Uses `mujoco.Renderer`; run headless with `MUJOCO_GL=egl` (or `osmesa`). Where no OpenGL
context can be made, `render_strip` returns a message instead of raising.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .run import WalkResult


def render_strip(
    result: "WalkResult", path: Path, width: int = 320, height: int = 400
) -> str | None:
    """Render the recorded frames side by side into one PNG; None on success, else why not."""
    if not result.frames_qpos:
        return "no frames recorded"
    os.environ.setdefault("MUJOCO_GL", "egl")
    m = result.g1.model
    d = mujoco.MjData(m)
    try:
        renderer = mujoco.Renderer(m, height=height, width=width)
    except Exception as e:  # no GL context (no EGL/OSMesa, no display)
        return (
            f"frame strip skipped: no OpenGL context for offscreen rendering "
            f"(MUJOCO_GL={os.environ.get('MUJOCO_GL')}): {e}. "
            "Install EGL (libegl1) or OSMesa (libosmesa6) and set MUJOCO_GL=egl or osmesa."
        )
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance = 2.0
    cam.azimuth = 120.0
    cam.elevation = -12.0
    images = []
    try:
        for _t, q in result.frames_qpos:
            d.qpos[:] = q
            mujoco.mj_forward(m, d)
            com = d.subtree_com[0]
            cam.lookat[:] = [com[0], com[1] * 0.3, max(com[2] - 0.15, 0.3)]
            renderer.update_scene(d, camera=cam)
            img = renderer.render().copy()
            img[:3, :, :] = 255
            images.append(img)
            images.append(np.full((height, 4, 3), 255, np.uint8))
    finally:
        renderer.close()
    strip = np.concatenate(images[:-1], axis=1)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.imsave(path, strip)
    return None
