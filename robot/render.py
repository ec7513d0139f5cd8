"""Pictures of a scene: a fixed overview camera and the robot's head camera,
rendered headless with TinyRenderer and written as PNG."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import matplotlib.image
import numpy as np
import pybullet as p

from robot.perception import CAMERA_FOV, view_matrices
from robot.scene import Scene
from robot.tables import TABLE_TOP, TABLE_X

Camera = Literal["overview", "head"]


def render(scene: Scene, camera: Camera = "overview", size: tuple[int, int] = (640, 480)) -> np.ndarray:
    """An RGB image (h, w, 3) of the scene."""
    w, h = size
    c = scene.client
    if camera == "head":
        view, _ = view_matrices(scene)
        proj = p.computeProjectionMatrixFOV(CAMERA_FOV, w / h, 0.05, 8.0, physicsClientId=c)
    else:
        table = scene.current_table()
        tx, ty = table.to_world(TABLE_X - 0.2, 0.0)
        # from the user's side of the table, looking back at the robot
        view = p.computeViewMatrixFromYawPitchRoll([tx, ty, TABLE_TOP], 1.7, 90.0, -45.0, 0, 2,
                                                   physicsClientId=c)
        proj = p.computeProjectionMatrixFOV(55.0, w / h, 0.05, 10.0, physicsClientId=c)
    _, _, rgba, _, _ = p.getCameraImage(w, h, view, proj, renderer=p.ER_TINY_RENDERER,
                                        lightDirection=[1.0, 0.5, 2.0], shadow=0, physicsClientId=c)
    return np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3]


def save_png(scene: Scene, path: str | Path, camera: Camera = "overview", size: tuple[int, int] = (640, 480)) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(out, render(scene, camera, size))  # no pyplot: the host's backend is untouched
    return out
