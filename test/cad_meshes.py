"""Meshes as CAD exports and scans come, built for the tests (trimesh, no boolean union).

- ``brick``: a toy brick, open at the bottom and hollow: a top plate, four thin walls,
  four studs and five inner tubes, each a separate closed body overlapping the others
  where they meet, as a CAD export writes them.
- ``crossed_boxes``: a cube with a bar pushed through it (two shells, each inside the
  other in part).
- ``scanned_sphere``: a sphere with holes where a scan saw nothing (open, one shell).
Dimensions are in metres; the functions return trimesh meshes.
"""
from __future__ import annotations

import numpy as np
import trimesh
from trimesh.transformations import translation_matrix as at

BRICK = {'size': (0.08, 0.08), 'height': 0.048, 'wall': 0.0015, 'plate': 0.002,
         'stud': 0.008, 'stud_height': 0.004,
         'studs': [(x, y) for x in (-0.02, 0.02) for y in (-0.02, 0.02)],
         'tubes': [(0.0, 0.0)] + [(x, y) for x in (-0.02, 0.02) for y in (-0.02, 0.02)]}


def brick() -> trimesh.Trimesh:
    """The toy brick of ``BRICK`` (8 x 8 x 5.2 cm, 14 bodies)."""
    b = BRICK
    (sx, sy), height, wall, plate = b['size'], b['height'], b['wall'], b['plate']
    inner = height - plate
    parts = [trimesh.creation.box((sx, sy, plate), at([0, 0, height - plate / 2]))]
    for x, y, ex, ey in (((sx - wall) / 2, 0, wall, sy), (-(sx - wall) / 2, 0, wall, sy),
                         (0, (sy - wall) / 2, sx, wall), (0, -(sy - wall) / 2, sx, wall)):
        parts.append(trimesh.creation.box((ex, ey, inner), at([x, y, inner / 2])))
    for x, y in b['studs']:
        parts.append(trimesh.creation.cylinder(b['stud'], b['stud_height'], sections=32,
                                               transform=at([x, y, height + 0.002])))
    for x, y in b['tubes']:
        parts.append(trimesh.creation.annulus(0.006, 0.0085, inner, sections=32,
                                              transform=at([x, y, inner / 2])))
    return trimesh.util.concatenate(parts)


def crossed_boxes() -> trimesh.Trimesh:
    """A 6 cm cube with a 10 x 2 x 2 cm bar through its middle (two overlapping shells)."""
    return trimesh.util.concatenate([trimesh.creation.box((0.06, 0.06, 0.06)),
                                     trimesh.creation.box((0.10, 0.02, 0.02))])


def scanned_sphere(radius: float = 0.04, holes: float = 0.05, seed: int = 1
                   ) -> trimesh.Trimesh:
    """A sphere with a share ``holes`` of its triangles missing (an open scan)."""
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    keep = np.random.default_rng(seed).random(len(sphere.faces)) >= holes
    return trimesh.Trimesh(sphere.vertices, sphere.faces[keep], process=False)
