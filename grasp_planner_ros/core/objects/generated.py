"""Shapes the project never tuned on, generated from seeds: the unseen-object bench's objects.

In the spirit of EGAD (Morrison et al. 2020, "EGAD! an Evolved Grasping Analysis
Dataset for diversity and reproducibility in robotic manipulation": shapes graded by
complexity and graspability) but drawn, not evolved: each seed gives one watertight,
star-shaped mesh of one of three families, 5 to 14 cm across its longest side, some of
them flat (the shortest side down to a quarter of the longest, and 3.5 cm):

- ``superquadric``: Barr's superellipsoid (1981): |x/a|^(2/e2) + |y/b|^(2/e2) raised to
  e2/e1, plus |z/c|^(2/e1), equal to 1; e1, e2 in 0.2 .. 1.6 (boxes, cylinders, pillows,
  diamonds, spheres).
- ``blob``: an ellipsoid whose radius is raised and lowered by 3 to 7 Gaussian bumps
  and dents on the sphere of directions (organic, concave shapes).
- ``union``: 2 to 4 rounded boxes, cylinders and ellipsoids, each through a common core
  point, joined with filleted seams (L, T and cross shapes, stacked parts). Rounded, as
  machined and moulded parts are: a hard edge that the mesh's vertices do not follow
  leaves a staircase of spurious sharp edges that the sharp-edge filter (paper 3.6.1)
  rejects (hard-edged unions lost 40 to 70 % of their contact candidates to it, the
  other families none).

Every family is a radial function of the direction from a centre inside the shape (a
union of convex parts that all hold the centre is star-shaped about it: its radius is
the largest of theirs), so the mesh is an icosphere with each vertex moved out to the
surface: closed, one shell, no self-intersection. A shape's resting poses on a table
are its stable poses (supports.py). The seeds of ``SETS['tuning']`` are the ones any
tuning may look at; ``SETS['test']`` are kept for measurement only. Units: metres.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

FAMILIES = ('superquadric', 'blob', 'union')
SIZE_RANGE = (0.05, 0.14)   # m: the longest side
MIN_ASPECT = 0.25           # the shortest side's least share of the longest
MIN_SIDE = 0.035            # m: and never thinner than this (what a fingertip pinch spans)
SUBDIVISIONS = 5            # icosphere: 10 242 vertices, 20 480 triangles
UNION_SOFTNESS = 8.0        # the p of a union's p-norm of its parts' radii
SETS = {'tuning': tuple(range(0, 12)), 'test': tuple(range(1000, 1012))}


@dataclass(frozen=True)
class GeneratedShape:
    """One generated object: its name (family and seed), family, mesh (m) and ``centre``.

    ``centre``: the point (m, mesh frame) the shape is star-shaped about.
    """

    name: str
    family: str
    seed: int
    mesh: trimesh.Trimesh
    centre: np.ndarray


def _superellipsoid(local: np.ndarray, half: np.ndarray, e1: float, e2: float) -> np.ndarray:
    """Barr's inside-outside function of points ``local`` (N,3): 1 on the surface."""
    a = np.abs(local / half) + 1e-12
    return (a[:, 0] ** (2 / e2) + a[:, 1] ** (2 / e2)) ** (e2 / e1) + a[:, 2] ** (2 / e1)


def _superquadric(rng: np.random.Generator, d: np.ndarray) -> np.ndarray:
    """Radius of a unit-extent superellipsoid along unit directions ``d`` (N,3).

    Its inside-outside function is homogeneous of degree 2 / e1: the point t d lies on
    the surface for t = F(d) ^ (-e1 / 2).
    """
    e1, e2 = rng.uniform(0.2, 1.6, size=2)
    return _superellipsoid(d, np.ones(3), e1, e2) ** (-e1 / 2)


def _blob(rng: np.random.Generator, d: np.ndarray) -> np.ndarray:
    """Radius of a bumped unit sphere along unit directions ``d`` (N,3)."""
    count = int(rng.integers(3, 8))
    centres = rng.normal(size=(count, 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    heights = rng.uniform(-0.35, 0.45, size=count)
    widths = rng.uniform(0.35, 0.9, size=count)  # rad
    angle = np.arccos(np.clip(d @ centres.T, -1.0, 1.0))  # (N, count)
    return 1.0 + np.sum(heights * np.exp(-(angle / widths) ** 2), axis=1)


def _part_exit(rng: np.random.Generator, d: np.ndarray) -> np.ndarray:
    """Exit distance along ``d`` from the origin through one random convex part.

    The part (a rounded box, a cylinder along z with rounded rims, or an ellipsoid:
    superellipsoids of exponents 0.25 / (0.25, 1) / 1; half sides 0.15 to 1) is turned
    at random and shifted by less than 0.8 of each half side, so it holds the origin.
    The exit is found by bisection (the part is convex: one crossing).
    """
    kind = rng.choice(['box', 'cylinder', 'ellipsoid'])
    half = rng.uniform(0.15, 1.0, size=3)
    if kind == 'cylinder':
        half[1] = half[0]
    rot = trimesh.transformations.random_rotation_matrix(rng.random(3))[:3, :3]
    start = -rng.uniform(-0.8, 0.8, size=3) * half  # the origin in the part's frame
    local = d @ rot  # directions in the part's frame
    e1, e2 = {'box': (0.25, 0.25), 'cylinder': (0.25, 1.0), 'ellipsoid': (1.0, 1.0)}[kind]
    low = np.zeros(len(d))
    high = np.full(len(d), 4.0 * float(np.linalg.norm(half)))
    for _ in range(40):  # 4 |half| / 2^40: far below a vertex spacing
        mid = 0.5 * (low + high)
        inside = _superellipsoid(start + mid[:, None] * local, half, e1, e2) < 1.0
        low, high = np.where(inside, mid, low), np.where(inside, high, mid)
    return 0.5 * (low + high)


def _union(rng: np.random.Generator, d: np.ndarray) -> np.ndarray:
    """Radius of a union of 2 to 4 convex parts that all hold the origin.

    A soft union: the parts' radii's 8-norm, a little over their largest where two
    meet, so that the seams are filleted, not creased.
    """
    radii = np.array([_part_exit(rng, d) for _ in range(int(rng.integers(2, 5)))])
    return np.sum(radii ** UNION_SOFTNESS, axis=0) ** (1.0 / UNION_SOFTNESS)


_RADIUS = {'superquadric': _superquadric, 'blob': _blob, 'union': _union}


def generate(seed: int) -> GeneratedShape:
    """Return the shape of ``seed`` (module doc): the same mesh for the same seed.

    The family cycles with the seed; the mesh is centred on its bounding box, its
    longest side drawn in SIZE_RANGE and the other two each a share of it in
    MIN_ASPECT .. 1, at least MIN_SIDE (so some shapes are flat or low).
    """
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f'seed must be a non-negative integer, got {seed!r}')
    family = FAMILIES[seed % len(FAMILIES)]
    rng = np.random.default_rng([seed, 4372])
    sphere = trimesh.creation.icosphere(subdivisions=SUBDIVISIONS)
    d = np.asarray(sphere.vertices)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    vertices = d * _RADIUS[family](rng, d)[:, None]
    extent = np.ptp(vertices, axis=0)
    longest = rng.uniform(*SIZE_RANGE)
    shares = np.concatenate([[1.0], rng.uniform(MIN_ASPECT, 1.0, size=2)])
    target = np.maximum(longest * rng.permutation(shares), MIN_SIDE)
    vertices = vertices * (target / extent)
    mesh = trimesh.Trimesh(vertices, sphere.faces, process=True)
    trimesh.smoothing.filter_taubin(mesh, iterations=3)
    shift = -mesh.bounds.mean(axis=0)
    mesh.apply_translation(shift)
    if not mesh.is_watertight or mesh.volume <= 0:
        raise RuntimeError(f'shape {seed}: the mesh is not a closed solid')
    return GeneratedShape(f'{family}_{seed}', family, seed, mesh, shift)


def write_shapes(folder: str | Path, seeds: tuple[int, ...]) -> dict[str, Path]:
    """Write the shapes of ``seeds`` as binary STL files in ``folder``; name -> path.

    A file that holds the same bytes already is left alone (a planner's cache keys
    hash it); others are written atomically.
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for seed in seeds:
        shape = generate(seed)
        path = out / f'{shape.name}.stl'
        data = shape.mesh.export(file_type='stl')
        if not path.is_file() or path.read_bytes() != data:
            tmp = path.with_name(f'{path.name}.{os.getpid()}.tmp')  # one per writer
            tmp.write_bytes(data)
            tmp.replace(path)
        paths[shape.name] = path
    return paths
