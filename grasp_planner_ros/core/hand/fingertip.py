"""The fingertip contact model of a finger, taken from its tip link's collision geometry.

The planner models a fingertip as a sphere (centre, radius) fixed in the tip link
frame: a contact lies one radius from the centre along the inverted surface normal.
Where the sphere comes from (``TipModel.source``):
- ``description``: ``tip_centre`` and ``tip_radius`` given in the hand description;
- ``collision sphere``: the tip link's only collision shape is a sphere;
- ``link origin``: the tip link has no collision geometry; a sphere of the described
  ``tip_radius`` at the link origin (the convention of the shipped hands);
- ``pad fit``: any other geometry (meshes, boxes, cylinders, several shapes). The
  pad point is where a ray from the distal part of the geometry along the pad axis
  (the direction the tip moves when the finger closes) leaves it; spheres tangent
  there (centre on the inward surface normal), of radii from 3 mm up to half the
  geometry's thickness, are compared by the *cap*: the directions about that normal
  (the model's ``axis``) in which the sphere's surface stays within
  ``tolerance`` of the real surface. The largest radius whose cap is at least 80 % of
  the best cap is taken (a rounded pad gets its own radius, a flat one a small sphere
  with a wide cap). A described ``tip_radius`` fixes the radius.
Contacts are accepted only within the cap (``contact_ok``), so that every contact the
list reports is a point of the real geometry to within the tolerance. All lengths in
metres, vectors in the tip link frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..base.errors import PlannerInputError
from ..base.lazy import lazy_module
from .urdf import CollisionShape, shape_mesh

trimesh = lazy_module('trimesh')

TIP_TOLERANCE = 1e-3  # m: largest gap between the sphere model and the real tip surface
_FIT_MARGIN = 0.8  # the fit keeps its deviation within 80 % of the tolerance
_MIN_RADIUS = 3e-3  # m


@dataclass(frozen=True)
class TipModel:
    """A fingertip sphere in the tip link frame and where it agrees with the link.

    ``centre`` (3,) m; ``radius`` m; ``axis`` (3,) unit pad direction; ``cap_deg``:
    contact directions (centre to contact) within this angle of ``axis`` lie on the real
    geometry to within ``max_error`` (m); 180 for a sphere that is the geometry itself.
    """

    centre: np.ndarray
    radius: float
    axis: np.ndarray
    cap_deg: float
    max_error: float
    source: str

    @property
    def cos_cap(self) -> float:
        """cos(cap_deg): contact_ok's threshold."""
        return math.cos(math.radians(self.cap_deg))

    def contact_ok(self, direction: np.ndarray) -> bool:
        """Whether a unit contact direction (tip link frame, centre to contact) is in the cap."""
        return self.cap_deg >= 180.0 or float(direction @ self.axis) >= self.cos_cap


def _directions(axis: np.ndarray, angles_deg: np.ndarray, azimuths: int = 16) -> np.ndarray:
    """Return unit directions (A, azimuths, 3) at each angle from ``axis``."""
    t1 = np.cross(axis, [0.3, 0.5, 0.8])
    if np.linalg.norm(t1) < 1e-6:
        t1 = np.cross(axis, [1.0, 0.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(axis, t1)
    a = np.radians(angles_deg)[:, None, None]
    phi = np.linspace(0, 2 * np.pi, azimuths, endpoint=False)[None, :, None]
    return np.cos(a) * axis + np.sin(a) * (np.cos(phi) * t1 + np.sin(phi) * t2)


_ANGLES = np.arange(0.0, 90.1, 2.5)


def cap_of(mesh: trimesh.Trimesh, centre: np.ndarray, radius: float, axis: np.ndarray,
           tolerance: float) -> tuple[float, float]:
    """(cap in degrees, largest deviation in it, m) of a sphere against ``mesh``."""
    dirs = _directions(axis, _ANGLES)
    points = (centre + radius * dirs).reshape(-1, 3)
    _, dist, _ = trimesh.proximity.closest_point(mesh, points)
    worst = np.asarray(dist).reshape(dirs.shape[:2]).max(axis=1)
    bad = np.flatnonzero(worst > tolerance)
    last = (bad[0] - 1) if len(bad) else len(_ANGLES) - 1
    if last < 0:
        return 0.0, float(worst[0])
    return float(_ANGLES[last]), float(worst[:last + 1].max())


def fit_tip(shapes: list[CollisionShape], axis: np.ndarray, distal: np.ndarray,
            radius: float | None, where: str, tolerance: float = TIP_TOLERANCE) -> TipModel:
    """Fit the pad sphere of a tip link (module doc) with pad ``axis`` and ``distal`` axis.

    Both axes are unit vectors in the tip link frame: ``axis`` the closing motion of the
    tip, ``distal`` from the finger's last joint towards the tip.
    """
    mesh = trimesh.util.concatenate([shape_mesh(s, s.origin, 48, 4) for s in shapes])
    samples, _ = trimesh.sample.sample_surface_even(mesh, 4000, seed=3)
    along = samples @ distal
    core = samples[along >= np.quantile(along, 0.7)].mean(axis=0)
    hits, _, tris = mesh.ray.intersects_location([core], [axis], multiple_hits=True)
    if len(hits):
        last = int(np.argmax((hits - core) @ axis))
        pad, normal = hits[last], mesh.face_normals[tris[last]]
    else:
        nearest = int(np.argmax(samples @ axis))
        pad = samples[nearest]
        normal = mesh.face_normals[mesh.nearest.on_surface([pad])[2][0]]
    normal = normal if normal @ axis >= 0 else -normal  # the pad faces the closing motion
    back, _, _ = mesh.ray.intersects_location([pad - 1e-6 * normal], [-normal],
                                              multiple_hits=True)
    thickness = float(np.max((pad - back) @ normal)) if len(back) else 2 * _MIN_RADIUS
    limit = tolerance * _FIT_MARGIN
    if radius is not None:
        radii = np.array([radius])
    else:
        radii = np.geomspace(_MIN_RADIUS, max(_MIN_RADIUS, min(0.5 * thickness, 0.03)), 12)
    caps = [cap_of(mesh, pad - r * normal, r, normal, limit) for r in radii]
    best = max(c for c, _ in caps)
    if best <= 0.0:
        raise PlannerInputError(where, 'no fingertip sphere agrees with the tip geometry '
                                f'within {tolerance * 1000:.1f} mm; set tip_centre and '
                                'tip_radius in the description')
    pick = max(i for i, (c, _) in enumerate(caps) if c >= 0.8 * best)
    r = float(radii[pick])
    return TipModel(pad - r * normal, r, normal, caps[pick][0], caps[pick][1], 'pad fit')


def tip_model(shapes: list[CollisionShape], axis: np.ndarray, distal: np.ndarray,
              radius: float | None, centre: tuple[float, float, float] | None,
              where: str) -> TipModel:
    """Derive the tip model of a finger by the rules of the module doc."""
    if centre is not None:
        assert radius is not None  # the description requires both together
        return TipModel(np.asarray(centre, float), radius, axis, 180.0, 0.0, 'description')
    spheres = [s for s in shapes if s.kind == 'sphere']
    if len(shapes) == 1 and spheres:
        sphere = spheres[0]
        if radius is not None and abs(radius - sphere.params[0]) > 1e-6:
            raise PlannerInputError(where, f'tip_radius {radius} disagrees with the tip link\'s '
                                    f'collision sphere of radius {sphere.params[0]}; drop '
                                    'tip_radius, or give tip_centre too to override')
        return TipModel(sphere.origin[:3, 3].copy(), float(sphere.params[0]), axis, 180.0,
                        0.0, 'collision sphere')
    if not shapes:
        if radius is None:
            raise PlannerInputError(where, 'the tip link has no collision geometry; give '
                                    'tip_radius (a sphere at the link origin) or tip_centre '
                                    'and tip_radius')
        return TipModel(np.zeros(3), radius, axis, 180.0, 0.0, 'link origin')
    return fit_tip(shapes, axis, distal, radius, where)
