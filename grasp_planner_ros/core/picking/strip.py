"""A PNG strip of a pick's phases: one picture at the end of each (execution.py).

MuJoCo's offscreen renderer draws the simulated scene itself where an OpenGL context
can be made (``MUJOCO_GL=egl`` without a display; the command line sets it); elsewhere
the project's own renderer (pictures/render.py, matplotlib) draws the same state: the
hand's collision shapes at the simulated joint values and wrist pose, the object's mesh
at its simulated pose and a patch of the table. ``renderer`` says which drew the strip.
"""
from __future__ import annotations

import io
from pathlib import Path

import mujoco
import numpy as np
import trimesh

from ..lists.grasp_list import atomic_write_bytes
from ..pictures.render import render_meshes_image
from ..pictures.scene import placed_shapes, shape_mesh
from .execution import body_pose
from .scene import PickScene, plane_frame

WIDTH, HEIGHT = 320, 260   # pixels per phase
CAMERA_DISTANCE = 0.55     # m from the object
TABLE_PATCH = 0.3          # m: side of the table patch the own renderer draws


class PhaseStrip:
    """Collects one picture per phase (a PhaseHook) and writes them side by side."""

    def __init__(self, scene: PickScene, mesh: trimesh.Trimesh) -> None:
        self.mesh = mesh
        self.frames: list[tuple[str, np.ndarray]] = []
        self.renderer = 'MuJoCo offscreen'
        self._mujoco = None
        try:
            self._mujoco = mujoco.Renderer(scene.model, HEIGHT, WIDTH)
        except Exception:  # no OpenGL context here (MuJoCo raises several kinds)
            self.renderer = 'own renderer (no OpenGL context for MuJoCo)'

    def __call__(self, name: str, scene: PickScene) -> None:
        """Picture the scene at the end of phase ``name``."""
        image = self._render_mujoco(scene) if self._mujoco is not None else \
            self._render_own(name, scene)
        self.frames.append((name, image))

    def _render_mujoco(self, scene: PickScene) -> np.ndarray:
        camera = mujoco.MjvCamera()
        camera.lookat[:] = scene.data.xipos[scene.object_body]
        camera.distance, camera.azimuth, camera.elevation = CAMERA_DISTANCE, 135.0, -25.0
        self._mujoco.update_scene(scene.data, camera=camera)
        return self._mujoco.render().copy()

    def _render_own(self, name: str, scene: PickScene) -> np.ndarray:
        hand = scene.hand
        q = scene.data.qpos[scene.qadr].copy()
        palm = body_pose(scene, scene.palm_body)
        meshes = [(shape_mesh(s.shape, s.pose), (0.30, 0.50, 0.86, 0.6))
                  for s in placed_shapes(hand, q, palm)]
        obj = self.mesh.copy()
        obj.apply_transform(body_pose(scene, scene.object_body))
        meshes.append((obj, (0.80, 0.80, 0.83)))
        top = plane_frame(scene.support)
        up, middle = top[:3, 2], obj.bounds.mean(axis=0)
        patch = trimesh.creation.box((TABLE_PATCH, TABLE_PATCH, 0.004))
        pose = top.copy()  # under the object, its top face on the table
        pose[:3, 3] = middle - up * (float((middle - top[:3, 3]) @ up) + 0.002)
        patch.apply_transform(pose)
        meshes.append((patch, (0.6, 0.45, 0.3)))
        return render_meshes_image(meshes, name, (WIDTH, HEIGHT))

    def save(self, path: str | Path) -> None:
        """Write the pictures side by side, each titled with its phase, as PNG (atomic)."""
        from PIL import Image, ImageDraw

        if not self.frames:
            raise ValueError('no phase was pictured')
        height = max(img.shape[0] for _, img in self.frames)
        strip = Image.new('RGB', (sum(img.shape[1] for _, img in self.frames), height),
                          'white')
        x = 0
        for name, img in self.frames:
            strip.paste(Image.fromarray(img), (x, 0))
            draw = ImageDraw.Draw(strip)
            draw.rectangle((x, 0, x + img.shape[1] - 1, 15), fill=(255, 255, 255))
            draw.text((x + 6, 2), name, fill=(0, 0, 0))
            x += img.shape[1]
        buffer = io.BytesIO()
        strip.save(buffer, format='PNG')
        atomic_write_bytes(path, buffer.getvalue())
