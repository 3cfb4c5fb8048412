#!/usr/bin/env python3
"""Write the default objects the project ships (metres): a mug, a box and a can.

The body is a closed cylinder (radius 4 cm, height 9.5 cm) and the handle a torus
(major radius 2.6 cm, tube 0.8 cm) standing beside it; the union is kept as two
overlapping shells (an open, non-watertight mesh, as scanned meshes often are).
Run from the repository root: ``python tools/generate_objects.py``.
"""
from pathlib import Path

import numpy as np
import trimesh

OUT = Path(__file__).resolve().parents[1] / 'grasp_planner_ros' / 'resources' / 'objects'


def mug() -> trimesh.Trimesh:
    """Build the mug mesh, base on z = 0, handle towards +x."""
    body = trimesh.creation.cylinder(radius=0.04, height=0.095, sections=48)
    body.apply_translation([0.0, 0.0, 0.0475])
    handle = trimesh.creation.torus(major_radius=0.026, minor_radius=0.008,
                                    major_sections=40, minor_sections=16)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    handle.apply_translation([0.052, 0.0, 0.05])
    return trimesh.util.concatenate([body, handle])


if __name__ == '__main__':
    OUT.mkdir(parents=True, exist_ok=True)
    mug().export(OUT / 'mug.obj')
    trimesh.creation.box((0.06, 0.05, 0.08)).export(OUT / 'box.stl')
    trimesh.creation.cylinder(radius=0.033, height=0.12, sections=40).export(OUT / 'can.stl')
