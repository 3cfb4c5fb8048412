"""An object seen from one viewpoint: the surface the camera saw and the volume behind it.

A segmented cloud of one object from one depth view holds the surface the camera saw and
nothing of its back. The planner wants a closed solid (collisions, the interior) and
surface samples with normals (contacts); this module builds that solid, the *shadow* of
what was seen (steps 1 to 3 in cloud_surface.py):

1. ``clean_cloud``: points on the support plane (within SUPPORT_MARGIN) or below it are
   the table and go; statistical outliers go (mean distance to the OUTLIER_K nearest
   beyond the cloud's mean + OUTLIER_SIGMA standard deviations, as PCL's
   StatisticalOutlierRemoval); one point per VOXEL cube is kept (their mean).
2. ``smoothed``: each point moves onto the plane fitted to its SMOOTH_K nearest
   neighbours (principal components: the fit's normal is its smallest axis, turned
   towards the viewpoint), which takes most of the sensor's axial noise out before the
   planner takes normals and curvature from the surface; after the triangulation (3),
   TAUBIN_STEPS of Taubin's smoothing (1995: no shrinking) take out the rest (on a can
   seen by the Kinect model at 0.6 m, the median angle between neighbour triangles
   17 -> 9 degrees with the plane fits at 3 mm, 1.3 with Taubin's passes too; 404 -> 0
   false creases over 80 degrees, which the sharp-edge filter would keep contacts off).
3. ``seen_surface``: Delaunay triangles of the points' view directions (a virtual camera
   at the viewpoint), less those with an edge over MAX_EDGE_STEPS voxels across the view
   (in metres at the edge's depth: outside the silhouette, holes, concavities);
   triangles across a depth jump stay (they close over what the nearer part hides).
4. ``shadow_solid``: every vertex of the seen surface pushed back along its view ray to
   the support plane or ``depth`` behind it, whichever comes first, and walls along the
   border: a closed mesh. The space behind the seen surface counts as occupied up to
   that bound, so no finger and no palm passes through the object's hidden back.
5. ``mirrored_solid`` (completion 'mirror'): the object taken as symmetric about a
   plane square to the table (``mirror_plane``, after Bohg et al. 2011), the shadow
   carved by the shadow of the mirrored view and cut to the convex hull of the seen and
   mirrored points: its back is the seen surface's mirror image, a guess of the hidden
   side.

Contacts belong on the seen surface (the planner keeps the samples that face the
viewpoint: ObjectModel ``visible_from``) and, with the completion, on the mirrored back
that faces directly away from it; never on the walls along the rays. numpy, scipy and
manifold3d's booleans (a point-cloud library would add a large wheel for steps that
are a few lines each here).
Units: metres; every array in the cloud's frame.
"""
from __future__ import annotations

import math

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from ..base.errors import PlannerInputError
from ..base.options import COMPLETIONS
from .cloud_surface import (MAX_POINTS, MIN_POINTS, border_edges, check_cloud, clean_cloud,
                            seen_surface, smoothed, taubin, unit_plane, view_frame)

MIN_DEPTH = 0.002        # m: the thinnest the hidden volume behind a point may be
SILHOUETTE_BAND = 0.005  # m: the cloud's sideways extremes that fix the mirror plane
MIRROR_TURNS = 12        # candidate mirror planes, square to the table, 15 degrees apart
MIRROR_SAMPLES = 800     # points mirrored to score a candidate plane
MIRROR_TIE = 0.02        # a plane turned further from the view must mirror 2 % fewer points
#                          into seen space to be kept
FREE_RADIUS = 0.006      # m across the view: farther from every seen point is outside
FREE_MARGIN = 0.005      # m in front of the seen surface counts as seen empty
MIN_ALONG = 0.3          # a ray steeper than this (cosine to the table) counts as this
CARVE_DEPTH = 0.5        # m: the shadows' reach where a mirrored view carves them
HULL_MARGIN = 0.001      # m: the convex hull of the seen and mirrored points, grown by this
FLAT_THICKNESS = 0.002   # m: a cloud thinner than this about its plane is a flat patch


def width_across(points: np.ndarray, viewpoint: np.ndarray) -> float:
    """Return the cloud's narrower extent across the view (m): the default hidden depth.

    The points projected on the plane square to the view axis; the smaller of the two
    extents along their principal axes.
    """
    local = (points - viewpoint) @ view_frame(points, viewpoint)
    across = local[:, :2] - local[:, :2].mean(axis=0)
    _, _, axes = np.linalg.svd(across, full_matrices=False)
    return float(np.min(np.ptp(across @ axes.T, axis=0)))


def _plane_offset(points: np.ndarray, normal: np.ndarray, side: np.ndarray) -> float:
    """Offset c (m) of a mirror plane ``normal . x = c`` for the cloud (mirror_plane)."""
    across = points @ side
    edge = (across <= across.min() + SILHOUETTE_BAND) | (across >= across.max() - SILHOUETTE_BAND)
    depths = points @ normal
    return max(float(np.median(depths[edge])), 0.5 * float(depths.min() + depths.max()))


def free_space_share(points: np.ndarray, images: np.ndarray, viewpoint: np.ndarray) -> float:
    """Return the share of ``images`` (M,3) the camera saw to be empty.

    A point is seen empty when its ray passes outside the cloud's silhouette (no seen
    point within FREE_RADIUS across the view: the camera saw past it) or meets the seen
    surface more than FREE_MARGIN behind the point (the camera saw through it).
    """
    frame = view_frame(points, viewpoint)
    seen = (points - viewpoint) @ frame
    local = (images - viewpoint) @ frame
    if np.any(local[:, 2] <= 0):
        return 1.0
    tree = cKDTree(seen[:, :2] / seen[:, 2:3])
    dist, near = tree.query(local[:, :2] / local[:, 2:3])
    outside = dist * local[:, 2] > FREE_RADIUS
    in_front = local[:, 2] < seen[near, 2] - FREE_MARGIN
    return float(np.mean(outside | in_front))


def mirror_plane(points: np.ndarray, viewpoint: np.ndarray, support: np.ndarray | None
                 ) -> tuple[np.ndarray, float] | None:
    """Return the symmetry plane (unit normal ``u``, offset c: u . x = c) of a completion.

    After Bohg et al. ("Mind the gap", ICRA 2011), for objects on a table: candidate
    planes square to the table (MIRROR_TURNS normals about its normal, from the view's
    horizontal direction ``h`` on; without a support, the plane square to the view
    axis alone), each at the depth along its normal of the cloud's sideways silhouette
    (the median of the points within SILHOUETTE_BAND of its extremes across the normal),
    or at the middle of the cloud's extent along the normal where that lies deeper (a
    top seen from above reaches the far side; the grazing side walls are missing). The
    plane kept mirrors the fewest points into space the camera saw empty
    (free_space_share), the one nearest square to the view among equals
    (MIRROR_TIE): a can is mirrored about its axis, a box seen across a corner about
    its diagonal. None when the view looks straight down the support's normal.
    """
    axis = points.mean(axis=0) - viewpoint
    if support is not None:
        axis = axis - (axis @ support[:3]) * support[:3]
    if float(np.linalg.norm(axis)) < 1e-6 * max(float(np.linalg.norm(points[0] - viewpoint)),
                                                1e-9):
        return None
    h = axis / np.linalg.norm(axis)
    if support is None:
        return h, _plane_offset(points, h, view_frame(points, viewpoint)[:, 0])
    up = support[:3]
    sample = points[::max(1, len(points) // MIRROR_SAMPLES)]
    best: tuple[float, np.ndarray, float] | None = None
    for k in range(MIRROR_TURNS):
        turn = math.pi * k / MIRROR_TURNS
        turn = turn if turn <= math.pi / 2 else turn - math.pi  # nearest square to the view first
        u = math.cos(turn) * h + math.sin(turn) * np.cross(up, h)
        c = _plane_offset(points, u, np.cross(up, u))
        images = sample + 2.0 * (c - sample @ u)[:, None] * u
        share = free_space_share(points, images, viewpoint)
        if best is None or share < best[0] - MIRROR_TIE:
            best = (share, u, c)
    assert best is not None
    return best[1], best[2]


def shadow_solid(points: np.ndarray, viewpoint: np.ndarray, support: np.ndarray | None = None,
                 depth: float | None = None) -> trimesh.Trimesh:
    """Return the closed solid of the seen surface and the volume it hides (step 4).

    ``points``: the cleaned, smoothed cloud (N,3, m); ``support``: the unit plane the
    object stands on, or None; ``depth`` (m): how far behind each seen point the hidden
    volume reaches at most, along the table when there is one (None: ``width_across``,
    an object as deep as it is wide).
    """
    front = seen_surface(points, viewpoint)
    used = np.unique(front)
    if len(used) < 3:
        raise PlannerInputError('object cloud', 'its view has no surface')
    remap = np.full(len(points), -1)
    remap[used] = np.arange(len(used))
    pts, front = points[used], remap[front]
    pts = taubin(pts, front)
    rays = pts - viewpoint
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    if depth is None:
        depth = width_across(pts, viewpoint)
    if not (math.isfinite(depth) and depth > 0):
        raise PlannerInputError('depth', f'must be a positive number of metres, got {depth!r}')
    reach = np.full(len(pts), float(depth))
    if support is not None:
        down = rays @ support[:3]
        # ``depth`` counts along the table: a ray looking down goes further to cover it.
        reach /= np.maximum(np.sqrt(np.maximum(1.0 - down ** 2, 0.0)), MIN_ALONG)
        to_plane = -(pts @ support[:3] + support[3]) / np.where(down < 0, down, -np.inf)
        reach = np.minimum(reach, np.where(down < 0, to_plane, np.inf))
    back = pts + rays * np.maximum(reach, MIN_DEPTH)[:, None]
    n = len(pts)
    border = border_edges(front)
    a, b = border[:, 0], border[:, 1]
    walls = np.concatenate([np.column_stack([b, a, a + n]), np.column_stack([b, a + n, b + n])])
    faces = np.concatenate([front, front[:, ::-1] + n, walls])
    return trimesh.Trimesh(np.vstack([pts, back]), faces, process=True)


def mirrored_solid(points: np.ndarray, viewpoint: np.ndarray,
                   support: np.ndarray | None) -> trimesh.Trimesh:
    """Return the solid completed by symmetry: what both the view and its mirror allow.

    Space carving (Laurentini's visual hull) with a second, virtual view: the object
    mirrored about ``mirror_plane`` is seen from the mirrored viewpoint as the camera saw
    it, so it lies in the shadow of that view too; the solid is the intersection of the
    two shadows (each CARVE_DEPTH deep, or to the table), by manifold3d's exact booleans.
    Two shadows meet in wedges beyond the silhouettes (where their walls along the rays
    cross) that neither view can carve: the solid is also cut to the convex hull of the
    seen points, their mirror images and both dropped onto the table (HULL_MARGIN out),
    so that the guessed back ends where the mirrored surface does. Its surface is the
    seen surface, its mirror image (the guessed back, facing away from the viewpoint)
    and walls along the rays. Without a mirror plane (a view straight down), the shadow
    alone.
    """
    shadow = shadow_solid(points, viewpoint, support, CARVE_DEPTH)
    plane = mirror_plane(points, viewpoint, support)
    if plane is None:
        return shadow
    h, offset = plane
    mirror = np.eye(4)
    mirror[:3, :3] -= 2.0 * np.outer(h, h)
    mirror[:3, 3] = 2.0 * offset * h
    image = shadow.copy()
    image.apply_transform(mirror)  # trimesh turns the faces inside out for det -1
    carved = trimesh.boolean.intersection([shadow, image, _guess_hull(points, mirror, support)],
                                          engine='manifold')
    if len(carved.faces) == 0:
        raise PlannerInputError('object cloud', 'its mirror image and it share no volume')
    return carved


def _guess_hull(points: np.ndarray, mirror: np.ndarray, support: np.ndarray | None
                ) -> trimesh.Trimesh:
    """Return the convex hull of the points, their images and their feet, HULL_MARGIN out.

    ``mirror``: the 4x4 reflection about the mirror plane; the feet are the points and
    images dropped onto ``support`` (the object stands on it: the space under what was
    seen or guessed down to the table stays in).
    """
    both = np.vstack([points, points @ mirror[:3, :3].T + mirror[:3, 3]])
    if support is not None:
        both = np.vstack([both, both - (both @ support[:3] + support[3])[:, None] * support[:3]])
    hull = trimesh.convex.convex_hull(both)
    return trimesh.Trimesh(hull.vertices + HULL_MARGIN * hull.vertex_normals, hull.faces)


def object_solid(points: np.ndarray, viewpoint: object, support: object = None,
                 depth: float | None = None, max_points: int = MAX_POINTS,
                 completion: str = 'none') -> trimesh.Trimesh:
    """Check, clean and smooth an object's cloud and return its shadow solid (module doc).

    ``points``: (N,3) m in the cloud's frame, ``viewpoint``: the camera's position in that
    frame (m), ``support``: the plane (a, b, c, d; normal up) the object stands on, or
    None. Raises PlannerInputError naming the input for a bad cloud, too few points left
    after cleaning, or a flat patch (no grasp can close on one plane's points alone).
    """
    pts, view = check_cloud(points, viewpoint, max_points)
    return checked_solid(pts, view, unit_plane(support), depth, completion)


def checked_solid(pts: np.ndarray, view: np.ndarray, plane: np.ndarray | None,
                  depth: float | None, completion: str) -> trimesh.Trimesh:
    """Return the solid of a cloud already checked (object_solid's work after its checks).

    ``pts`` and ``view`` as check_cloud returns them, ``plane`` as unit_plane does.
    """
    kept = clean_cloud(pts, plane)
    if len(kept) < MIN_POINTS:
        raise PlannerInputError('object cloud', f'{len(kept)} points left of {len(pts)} once '
                                'the table, outliers and duplicates are dropped, fewer than '
                                f'{MIN_POINTS}')
    centred = kept - kept.mean(axis=0)
    thickness = float(np.linalg.svd(centred, compute_uv=False)[-1] / math.sqrt(len(kept)))
    if thickness < FLAT_THICKNESS:
        raise PlannerInputError('object cloud', f'a flat patch ({thickness * 1000:.1f} mm '
                                'thick about its plane): every normal faces one way, no grasp '
                                'closes on it')
    if completion not in COMPLETIONS:
        raise PlannerInputError('completion', f'must be one of {", ".join(COMPLETIONS)}, got '
                                f'{completion!r}')
    surface, _ = smoothed(kept, view)
    if completion == 'mirror':
        return mirrored_solid(surface, view, plane)
    return shadow_solid(surface, view, plane, depth)
