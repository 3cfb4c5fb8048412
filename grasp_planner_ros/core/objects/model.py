"""Object model (paper 3.3): the surface as sampled contact points in a tree.

Every sample keeps its triangle and barycentric coordinates, from which its
outward normal, its curvature score (3.6.3) and its distance to sharp edges
(3.6.1) come. Units: metres, in the mesh frame after scaling.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..base.errors import PlannerInputError, StopCheck
from ..base.lazy import lazy_module
from ..base.voxels import voxel_values
from . import outer_surface
from .curvature import normalised_curvature, vertex_mean_curvature
from .sharp_edges import distance_to_segments, sharp_edges

trimesh = lazy_module('trimesh')
spatial = lazy_module('scipy.spatial')

MAX_SAMPLES = 200_000  # bound on surface samples (memory and time), see ObjectModel
MAX_FACES = 2_000_000  # default bound on the triangles of a mesh (memory and time)
MAX_MESH_BYTES = 512 * 2 ** 20  # default bound on a mesh file's size
FLAT_COS = math.cos(math.radians(5.0))  # flat patch: neighbour normals within 5 degrees
FLAT_OFFSET = 0.5e-3  # flat patch: neighbours within 0.5 mm of the sample's plane (m)
# Seen from a viewpoint: a sample whose normal is within 85 degrees of the direction to it.
FACING_DEG = 85.0
FACING_COS = math.cos(math.radians(FACING_DEG))


@dataclass(frozen=True)
class SurfaceSamples:
    """Uniform surface samples.

    Points (N,3) m, outward unit normals (N,3), triangle
    index (N,), barycentric coordinates (N,3), curvature score in [0,1] (N,) and
    distance (m) to the nearest sharp edge (N,; inf when the mesh has none, and beyond
    the model's ``sharp_reach``), and whether each lies on the outer surface (N, bool;
    outer_surface.py: only those are contact candidates).
    """

    points: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    barycentric: np.ndarray
    curvature_score: np.ndarray
    sharp_distance: np.ndarray
    outer: np.ndarray  # (N,) bool: on the outer surface, a contact candidate (outer_surface)


def load_mesh(path: str | Path, scale: float = 1.0, max_faces: int = MAX_FACES,
              max_bytes: int = MAX_MESH_BYTES) -> trimesh.Trimesh:
    """Read any mesh trimesh reads, scaled to metres, validated and cleaned.

    Raises PlannerInputError naming the file for a missing or unreadable file, a file
    over ``max_bytes`` or a mesh over ``max_faces`` triangles, an empty or degenerate
    mesh, non-finite vertices or a bad scale.
    """
    where = str(path)
    if not isinstance(scale, (int, float)) or not math.isfinite(scale) or scale <= 0:
        raise PlannerInputError(where, f'scale must be a positive number, got {scale!r}')
    p = Path(path)
    if not p.is_file():
        raise PlannerInputError(where, 'mesh file not found')
    if p.stat().st_size > max_bytes:
        raise PlannerInputError(where, f'mesh file is {p.stat().st_size} bytes, over the '
                                f'limit of {max_bytes} bytes')
    try:
        loaded = trimesh.load(p, force='mesh', process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise PlannerInputError(where, f'cannot read mesh: {type(exc).__name__}: {exc}') from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise PlannerInputError(where, 'mesh has no triangles')
    if len(loaded.faces) > max_faces:
        raise PlannerInputError(where, f'mesh has {len(loaded.faces)} triangles, over the '
                                f'limit of {max_faces}')
    vertices = np.asarray(loaded.vertices, dtype=float)
    if not np.all(np.isfinite(vertices)):
        raise PlannerInputError(where, 'mesh has NaN or infinite vertex coordinates')
    mesh = trimesh.Trimesh(vertices * float(scale), np.asarray(loaded.faces), process=True)
    mesh.update_faces(mesh.nondegenerate_faces(height=1e-12))
    mesh.update_faces(mesh.unique_faces())  # duplicated triangles would double-count
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0 or mesh.area <= 0:
        raise PlannerInputError(where, 'mesh is degenerate (zero surface area)')
    if min(mesh.extents) <= 0 and len(mesh.faces) < 2:
        raise PlannerInputError(where, 'mesh is degenerate')
    mesh.fix_normals()
    if not mesh.is_watertight:
        # Open mesh: orient the consistent winding so normals point away from the centre.
        outward = np.einsum('ij,ij->i', mesh.face_normals,
                            mesh.triangles_center - mesh.triangles_center.mean(axis=0))
        if float(np.sum(outward * mesh.area_faces)) < 0:
            mesh.invert()
    return mesh


def mesh_summary(report: dict) -> str:
    """One line on a mesh: shells, watertightness, exclusions, contact candidates.

    ``report``: ObjectModel.report, with Planner.edge_report's entries when planned.
    """
    r = report
    closed = 'watertight' if r['watertight'] else (
        f"not watertight ({r['open_edges']} open edges, {r.get('shared_edges', 0)} edges "
        'shared by more than two faces)')
    text = f"{r['shells']} shell(s), {closed}, {r['sharp_edges']} sharp edges"
    if r['outer_estimate']:
        text += (f"; outer surface estimated: {r['outer_sharp_edges']} sharp edges kept (the "
                 f"others are shell borders or inside), {r['outer_samples']} of "
                 f"{r['samples']} samples outer, {r['samples'] - r['outer_samples']} excluded "
                 'as inner (cavities, faces inside other shells)')
    else:
        text += f", {r['samples']} surface samples"
    if 'seen_samples' in r:
        text += (f"; {r['seen_samples']} of them on the surface seen from the viewpoint (or its "
                 'completed back)')
    if 'candidates' in r:
        text += (f"; {r['candidates']} of {r['outer_samples']} outer samples at least "
                 f"{r['edge_distance'] * 1000:.1f} mm from sharp edges "
                 f"({r['flat_edge_distance'] * 1000:.1f} mm on flat faces: "
                 f"{r['flat_candidates']} of them) are contact candidates")
    return text


def facing(mesh: trimesh.Trimesh, viewpoint: tuple[float, float, float],
           either_way: bool = False) -> np.ndarray:
    """Return which faces (F, bool) face ``viewpoint`` (m, mesh frame) within FACING_COS.

    ``either_way``: or face directly away from it (the completed back of a solid from
    one view); walls along the view rays are neither.
    """
    towards = np.asarray(viewpoint, float) - mesh.triangles_center
    towards /= np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-12)
    cos = np.einsum('ij,ij->i', mesh.face_normals, towards)
    return (np.abs(cos) if either_way else cos) >= FACING_COS


@dataclass(frozen=True)
class InteriorGrid:
    """Voxels (bool, C order) a closed part of the object encloses; object frame, m.

    Voxel (i, j, k) spans ``origin + (i, j, k) * voxel`` to one voxel further; its border
    voxels are never enclosed.
    """

    values: np.ndarray
    origin: np.ndarray
    voxel: float


class ObjectModel:
    """A mesh ready for planning: samples, trees of fingertip centres, mass data.

    ``tree(r)`` indexes the fingertip-centre candidates ``points + r * normals``: a
    fingertip sphere of radius r centred there touches the surface at the sample
    from outside (METHOD_NOTES, contact convention). ``visible_from`` (m, mesh frame):
    the viewpoint of a solid built from one view (cloud_solid.py); only the samples that
    face it (FACING_COS) are contact candidates, the rest is what the camera did not see;
    with ``completed`` (the solid's back is a guess of the hidden surface), those that
    face directly away from it too.
    """

    def __init__(self, mesh: trimesh.Trimesh, name: str, path: Path | None, scale: float,
                 sample_step: float, sharp_angle_deg: float, seed: int = 0,
                 max_samples: int = MAX_SAMPLES, sharp_reach: float = math.inf,
                 should_stop: StopCheck | None = None,
                 visible_from: tuple[float, float, float] | None = None,
                 completed: bool = False) -> None:
        if not (sample_step > 0 and math.isfinite(sample_step)):
            raise PlannerInputError('sample_step', f'must be positive, got {sample_step}')
        self.mesh, self.name, self.path, self.scale = mesh, name, path, scale
        self.sharp_angle_deg, self.sample_step = sharp_angle_deg, sample_step
        count = max(16, int(math.ceil(mesh.area / sample_step ** 2)))
        if count > max_samples:
            raise PlannerInputError(str(path or name), f'surface of {mesh.area:.3g} m^2 needs '
                                    f'{count} samples at a {sample_step * 1000:.1f} mm step '
                                    f'(limit {max_samples}); is the mesh in millimetres? '
                                    'Pass a scale (0.001)')
        # Poisson-disc rejection always returns fewer points than asked; trimesh warns
        # about it every time, which is noise here.
        sampler_log = logging.getLogger('trimesh.sample')
        level = sampler_log.level
        sampler_log.setLevel(logging.ERROR)
        try:
            points, faces = trimesh.sample.sample_surface_even(
                mesh, count, radius=0.7 * sample_step, seed=seed)
        finally:
            sampler_log.setLevel(level)
        bary = trimesh.triangles.points_to_barycentric(mesh.triangles[faces], points)
        curv = normalised_curvature(vertex_mean_curvature(mesh))
        score = 1.0 - np.einsum('ij,ij->i', curv[mesh.faces[faces]], bary)
        normals = mesh.face_normals[faces]
        seen = None if visible_from is None else facing(mesh, visible_from, completed)
        edges, outer = self._outer_surface(mesh, points, normals, faces, sharp_angle_deg, seen)
        if seen is not None:
            outer = outer & seen[faces]
            self.report['seen_samples'] = int(outer.sum())
        sharp = distance_to_segments(points, edges, sharp_reach, should_stop)
        self.vertex_curvature = curv
        self.samples = SurfaceSamples(points, normals, faces, bary, np.clip(score, 0.0, 1.0),
                                      sharp, outer)
        self._trees: dict[float, spatial.cKDTree] = {}
        self._flat: dict[float, np.ndarray] = {}
        self.centre = (np.asarray(mesh.center_mass) if mesh.is_watertight and mesh.volume > 0
                       else np.average(mesh.triangles_center, axis=0, weights=mesh.area_faces))
        self.char_length = float(np.max(np.linalg.norm(mesh.vertices - self.centre, axis=1)))

    def _outer_surface(self, mesh: trimesh.Trimesh, points: np.ndarray, normals: np.ndarray,
                       faces: np.ndarray, angle_deg: float, seen: np.ndarray | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Sharp edges of the part and the outer-surface mask of the samples; the report.

        One watertight body: every sample, every sharp edge (between ``seen`` faces
        only, when given). Otherwise the estimate of outer_surface.py. ``self.report``
        says what was found and what was excluded.
        """
        every = sharp_edges(mesh, angle_deg, seen)
        report = {'shells': int(mesh.body_count), 'watertight': bool(mesh.is_watertight),
                  'open_edges': int(len(trimesh.grouping.group_rows(mesh.edges_sorted,
                                                                    require_count=1))),
                  'shared_edges': sum(len(g) > 2 for g in
                                      trimesh.grouping.group_rows(mesh.edges_sorted)),
                  'sharp_edges': len(every), 'samples': len(points)}
        occupancy = outer_surface.Occupancy(mesh, outer_surface.voxel_size(mesh))
        self._occupancy = occupancy
        self._interior = occupancy.enclosed(outer_surface.seal_size(mesh))
        if not outer_surface.needs_estimate(mesh):
            self.report = {**report, 'outer_estimate': False, 'outer_samples': len(points),
                           'outer_sharp_edges': len(every)}
            return every, np.ones(len(points), dtype=bool)
        seen = outer_surface.visibility(occupancy, points, normals)
        outer = seen >= outer_surface.OUTER_VISIBILITY
        edges = outer_surface.part_sharp_edges(mesh, occupancy, angle_deg)
        self.report = {**report, 'outer_estimate': True, 'outer_samples': int(outer.sum()),
                       'outer_sharp_edges': len(edges)}
        return edges, outer

    @property
    def interior(self) -> InteriorGrid:
        """The voxels inside a closed part of the object (enclosed, below)."""
        return InteriorGrid(self._interior, self._occupancy.origin, self._occupancy.voxel)

    def enclosed(self, points: np.ndarray) -> np.ndarray:
        """Tell which points (N,3, m) lie inside a closed part of the object.

        From the surface occupancy grid: a voxel no path of empty voxels joins to the
        grid's border is enclosed. A link clear of the surface (no crossing found)
        whose shape centre is enclosed lies wholly inside, watertight mesh or not (the
        collider's test: search/models/inside.cpp looks points up the same way).
        """
        grid = self.interior
        # The grid's border voxels are never enclosed: points outside it answer False.
        return voxel_values(grid.values, grid.origin, grid.voxel, points)

    def flat_patches(self, radius: float) -> np.ndarray:
        """Tell which samples (N, bool) lie on one plane within ``radius`` (m) of them.

        Evaluated for the samples within ``radius`` of a sharp edge (the others answer
        False: the filter keeps them anyway), against the outer samples (the surface a
        fingertip meets; outer_surface.py). Neighbours beyond a crease (normals more
        than the sharp angle apart) do not count; every other sample within ``radius``
        (and two sampling steps more, so that surface between samples is not missed)
        must have its normal within 5 degrees and lie within 0.5 mm of the sample's
        plane. A box's wall is flat up to its corners; a tessellated curve, or a plate
        with a stud standing on it, is not.
        """
        if radius not in self._flat:
            s = self.samples
            flat = np.zeros(len(s.points), dtype=bool)
            near = np.flatnonzero(s.sharp_distance < radius)
            if len(near):
                across = math.cos(math.radians(self.sharp_angle_deg))
                outer = np.flatnonzero(s.outer)
                hoods = spatial.cKDTree(s.points[outer]).query_ball_point(
                    s.points[near], radius + 2 * self.sample_step)
                for i, hood in zip(near.tolist(), hoods):
                    j = outer[np.asarray(hood, dtype=np.intp)]
                    cos = s.normals[j] @ s.normals[i]
                    j, cos = j[cos >= across], cos[cos >= across]
                    offset = np.abs((s.points[j] - s.points[i]) @ s.normals[i])
                    flat[i] = bool(np.all(cos >= FLAT_COS) and np.all(offset <= FLAT_OFFSET))
            self._flat[radius] = flat
        return self._flat[radius]

    def tree(self, tip_radius: float) -> spatial.cKDTree:
        """Return the scipy k-d tree of the fingertip-centre candidates for a tip radius."""
        if tip_radius not in self._trees:
            s = self.samples
            self._trees[tip_radius] = spatial.cKDTree(s.points + tip_radius * s.normals)
        return self._trees[tip_radius]


def load_object(path: str | Path, scale: float = 1.0, *, sample_step: float,
                sharp_angle_deg: float = 80.0, name: str | None = None) -> ObjectModel:
    """Load, validate and model the object mesh at ``path`` scaled by ``scale``."""
    mesh = load_mesh(path, scale)
    p = Path(path).resolve()
    return ObjectModel(mesh, name or p.stem, p, float(scale), sample_step, sharp_angle_deg)
