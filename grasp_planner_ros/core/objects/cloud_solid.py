"""An object seen from one viewpoint: the surface the camera saw and the volume behind it.

A segmented cloud of one object from one depth view holds the surface the camera saw and
nothing of its back. The planner wants a closed solid (collisions, the interior) and
surface samples with normals (contacts); this module builds that solid, the *shadow* of
what was seen:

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
   carved by the shadow of the mirrored view: its back is the seen surface's mirror
   image, a guess of the hidden side.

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
from scipy.sparse import coo_matrix
from scipy.spatial import Delaunay, cKDTree

from ..base.errors import PlannerInputError
from ..base.options import COMPLETIONS

SUPPORT_MARGIN = 0.005   # m above the support plane that still counts as the table
OUTLIER_K = 12           # neighbours of the outlier test
OUTLIER_SIGMA = 2.0      # standard deviations beyond the mean neighbour distance: outlier
VOXEL = 0.003            # m: one point per cube of this edge
SMOOTH_K = 24            # neighbours of the local plane fit
TAUBIN_STEPS = 10        # Taubin smoothing passes over the seen surface's mesh
MAX_EDGE_STEPS = 4.0     # longest triangle edge across the view, in VOXEL edges
MIN_DEPTH = 0.002        # m: the thinnest the hidden volume behind a point may be
MIN_POINTS = 100         # fewer (after cleaning): no surface to plan on
MAX_POINTS = 1_000_000   # default bound on the points of one object's cloud
SILHOUETTE_BAND = 0.005  # m: the cloud's sideways extremes that fix the mirror plane
MIRROR_TURNS = 12        # candidate mirror planes, square to the table, 15 degrees apart
MIRROR_SAMPLES = 800     # points mirrored to score a candidate plane
MIRROR_TIE = 0.02        # a plane turned further from the view must mirror 2 % fewer points
#                          into seen space to be kept
FREE_RADIUS = 0.006      # m across the view: farther from every seen point is outside
FREE_MARGIN = 0.005      # m in front of the seen surface counts as seen empty
MIN_ALONG = 0.3          # a ray steeper than this (cosine to the table) counts as this
CARVE_DEPTH = 0.5        # m: the shadows' reach where a mirrored view carves them
MIN_ISLAND = 20          # triangles: smaller parts of the seen surface are stray points
FLAT_THICKNESS = 0.002   # m: a cloud thinner than this about its plane is a flat patch


def check_cloud(points: np.ndarray, viewpoint: object, max_points: int = MAX_POINTS
                ) -> tuple[np.ndarray, np.ndarray]:
    """Return the cloud (N,3 float) and viewpoint (3,) or raise PlannerInputError.

    Refused: not N x 3 numbers, a NaN or infinite coordinate, fewer than MIN_POINTS or
    more than ``max_points`` points, no viewpoint or a viewpoint among the points.
    """
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.issubdtype(pts.dtype, np.number):
        raise PlannerInputError('object cloud', f'expected N x 3 numbers, got shape '
                                f'{pts.shape} of {pts.dtype}')
    pts = pts.astype(float)
    bad = int(np.sum(~np.all(np.isfinite(pts), axis=1)))
    if bad:
        raise PlannerInputError('object cloud', f'{bad} of {len(pts)} points have a NaN or '
                                'infinite coordinate (drop them first)')
    if len(pts) < MIN_POINTS:
        raise PlannerInputError('object cloud', f'{len(pts)} points, fewer than the '
                                f'{MIN_POINTS} a surface needs')
    if len(pts) > max_points:
        raise PlannerInputError('object cloud', f'{len(pts)} points, over the limit of '
                                f'{max_points}')
    if viewpoint is None:
        raise PlannerInputError('viewpoint', 'missing: where the camera was, in the '
                                "cloud's frame (m), tells the seen side from the hidden one")
    view = np.asarray(viewpoint, dtype=float).reshape(-1)
    if view.shape != (3,) or not np.all(np.isfinite(view)):
        raise PlannerInputError('viewpoint', f'must be 3 finite numbers, got {viewpoint!r}')
    if float(np.min(np.linalg.norm(pts - view, axis=1))) < 0.01:
        raise PlannerInputError('viewpoint', 'lies within 1 cm of the cloud: it must be the '
                                "camera's position in the cloud's frame")
    return pts, view


def unit_plane(support: object) -> np.ndarray | None:
    """Return a plane (a, b, c, d) with a unit normal, or None; PlannerInputError if bad."""
    if support is None:
        return None
    plane = np.asarray(support, dtype=float).reshape(-1)
    norm = float(np.linalg.norm(plane[:3])) if plane.shape == (4,) else 0.0
    if plane.shape != (4,) or not np.all(np.isfinite(plane)) or norm < 1e-9:
        raise PlannerInputError('support', f'must be a plane a, b, c, d (a x + b y + c z + d = '
                                f'0, normal up) with a nonzero normal, got {support!r}')
    return plane / norm


def clean_cloud(points: np.ndarray, support: np.ndarray | None = None) -> np.ndarray:
    """Drop the table, the outliers and the duplicates (module doc, step 1)."""
    pts = points
    if support is not None:
        pts = pts[pts @ support[:3] + support[3] > SUPPORT_MARGIN]
    if len(pts) > OUTLIER_K:
        dist, _ = cKDTree(pts).query(pts, k=OUTLIER_K + 1)
        mean = dist[:, 1:].mean(axis=1)
        pts = pts[mean <= mean.mean() + OUTLIER_SIGMA * mean.std()]
    if len(pts):
        cells = np.floor(pts / VOXEL).astype(np.int64)
        _, owner = np.unique(cells, axis=0, return_inverse=True)
        owner = owner.reshape(-1)
        sums = np.zeros((owner.max() + 1, 3))
        np.add.at(sums, owner, pts)
        pts = sums / np.bincount(owner)[:, None]
    return pts


def smoothed(points: np.ndarray, viewpoint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the points moved onto their local planes and those planes' unit normals.

    Normals (N,3) point towards ``viewpoint`` (module doc, step 2).
    """
    k = min(SMOOTH_K, len(points))
    _, near = cKDTree(points).query(points, k=k)
    hood = points[near]                                   # (N,k,3)
    centre = hood.mean(axis=1)
    spread = hood - centre[:, None]
    _, vectors = np.linalg.eigh(np.einsum('nki,nkj->nij', spread, spread))
    normals = vectors[:, :, 0]                            # smallest axis of each fit
    towards = viewpoint - points
    normals *= np.where(np.einsum('ij,ij->i', normals, towards) < 0, -1.0, 1.0)[:, None]
    offset = np.einsum('ij,ij->i', points - centre, normals)
    return points - offset[:, None] * normals, normals


def _view_frame(points: np.ndarray, viewpoint: np.ndarray) -> np.ndarray:
    """Rotation (3x3, columns x, y, z) of a virtual camera at the viewpoint facing the cloud."""
    z = points.mean(axis=0) - viewpoint
    z /= np.linalg.norm(z)
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _border_edges(triangles: np.ndarray) -> np.ndarray:
    """Return the edges (B,2) that only one triangle has, as that triangle winds them."""
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    _, first, counts = np.unique(np.sort(edges, axis=1), axis=0, return_index=True,
                                 return_counts=True)
    return edges[first[counts == 1]]


def _manifold(triangles: np.ndarray) -> np.ndarray:
    """Drop triangles until every vertex's fan is one disc, and the small islands.

    Where two parts of the seen surface touch at a single vertex, walls along the border
    would share an edge among four faces (not a closed solid); the triangles at such a
    vertex go, again until none is left. Islands of fewer than MIN_ISLAND triangles
    (stray points) go too.
    """
    for _ in range(100):
        border = _border_edges(triangles)
        per_vertex = np.bincount(border.ravel(), minlength=int(triangles.max(initial=0)) + 1)
        pinched = per_vertex > 2
        if not pinched.any():
            break
        triangles = triangles[~pinched[triangles].any(axis=1)]
        if len(triangles) == 0:
            return triangles
    if len(triangles) == 0:
        return triangles
    adjacency = trimesh.graph.face_adjacency(faces=triangles)
    labels = trimesh.graph.connected_component_labels(adjacency, node_count=len(triangles))
    sizes = np.bincount(labels)
    return triangles[sizes[labels] >= MIN_ISLAND]


def seen_surface(points: np.ndarray, viewpoint: np.ndarray) -> np.ndarray:
    """Return the triangles (M,3 indices into ``points``) of the seen surface (step 3).

    Wound so that their normals face the viewpoint.
    """
    local = (points - viewpoint) @ _view_frame(points, viewpoint)
    if np.any(local[:, 2] <= 0):
        raise PlannerInputError('viewpoint', 'some points lie beside or behind it: it must '
                                'be where the camera that saw them was')
    image = local[:, :2] / local[:, 2:3]                  # view directions, a plane at z = 1
    try:
        triangles = Delaunay(image).simplices
    except Exception as exc:  # qhull fails on points in a line
        raise PlannerInputError('object cloud', f'cannot triangulate its view: '
                                f'{type(exc).__name__}') from None
    corners = image[triangles]                            # (M,3,2)
    depths = local[triangles, 2]
    # Lateral length (m) of each edge: its length in the image times its mean depth.
    edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2) \
        * 0.5 * (depths + np.roll(depths, 1, axis=1))
    triangles = _manifold(triangles[edges.max(axis=1) <= MAX_EDGE_STEPS * VOXEL])
    if len(triangles) == 0:
        raise PlannerInputError('object cloud', 'its view has no surface (no triangle left)')
    a, b, c = (points[triangles[:, i]] for i in range(3))
    normal = np.cross(b - a, c - a)
    away = np.einsum('ij,ij->i', normal, viewpoint - (a + b + c) / 3) < 0
    triangles[away] = triangles[away][:, ::-1]
    return triangles


def taubin(points: np.ndarray, triangles: np.ndarray, steps: int = TAUBIN_STEPS,
           shrink: float = 0.5, inflate: float = -0.53) -> np.ndarray:
    """Return the vertices after Taubin's smoothing (umbrella operator); the border stays.

    The border's vertices have few neighbours: moved, they would fold triangles onto
    each other (degenerate walls, an open solid).
    """
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    n = len(points)
    rows, cols = np.concatenate([edges[:, 0], edges[:, 1]]), np.concatenate([edges[:, 1],
                                                                            edges[:, 0]])
    adjacency = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
    degree = np.maximum(np.asarray(adjacency.sum(axis=1)).ravel(), 1.0)
    free = np.ones(n, dtype=bool)
    free[_border_edges(triangles).ravel()] = False
    out = points.copy()
    for _ in range(steps):
        for factor in (shrink, inflate):
            move = adjacency @ out / degree[:, None] - out
            out[free] += factor * move[free]
    return out


def width_across(points: np.ndarray, viewpoint: np.ndarray) -> float:
    """Return the cloud's narrower extent across the view (m): the default hidden depth.

    The points projected on the plane square to the view axis; the smaller of the two
    extents along their principal axes.
    """
    local = (points - viewpoint) @ _view_frame(points, viewpoint)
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
    frame = _view_frame(points, viewpoint)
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
        return h, _plane_offset(points, h, _view_frame(points, viewpoint)[:, 0])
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
    border = _border_edges(front)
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
    Its surface is the seen surface, its mirror image (the guessed back, facing away
    from the viewpoint) and walls along the rays. Without a mirror plane (a view
    straight down), the shadow alone.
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
    carved = trimesh.boolean.intersection([shadow, image], engine='manifold')
    if len(carved.faces) == 0:
        raise PlannerInputError('object cloud', 'its mirror image and it share no volume')
    return carved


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
    plane = unit_plane(support)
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
