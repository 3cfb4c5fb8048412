"""Collision tests with python-fcl: hand links vs the object, finger vs finger.

Each link's URDF collision shapes become fcl objects. The shapes of a fingertip link
(spheres, boxes, cylinders; meshes by moving each vertex inward along its normal) are
tested shrunk by ``contact_tolerance`` (m) so that the tip touching the surface at its
contact is not a collision while a deeper penetration is. Link pairs joined by a joint,
or touching in the rest or open configuration, are never tested against each other;
every other pair is, the links of one finger among themselves included.
Poses are 4x4 matrices in metres: hand links in the root frame, the hand in the
object frame.
"""
from __future__ import annotations

import itertools
from collections.abc import Callable

import fcl
import numpy as np
import trimesh

from .hand import HandModel
from .urdf import CollisionShape


def _fcl_geometry(shape: CollisionShape, shrink: float) -> fcl.CollisionGeometry:
    """Return the fcl geometry of a shape, shrunk by ``shrink`` (m) on every side."""
    if shape.kind == 'box':
        return fcl.Box(*np.maximum(np.asarray(shape.params) - 2 * shrink, 1e-5))
    if shape.kind == 'cylinder':
        return fcl.Cylinder(max(shape.params[0] - shrink, 1e-5),
                            max(shape.params[1] - 2 * shrink, 1e-5))
    if shape.kind == 'sphere':
        return fcl.Sphere(max(shape.params[0] - shrink, 1e-5))
    vertices = shape.vertices
    if shrink > 0:
        normals = trimesh.Trimesh(shape.vertices, shape.faces, process=False).vertex_normals
        vertices = shape.vertices - shrink * normals
    bvh = fcl.BVHModel()
    bvh.beginModel(len(vertices), len(shape.faces))
    bvh.addSubModel(vertices, shape.faces)
    bvh.endModel()
    return bvh


def bounding_radius(kind: str, params: tuple, vertices: np.ndarray | None = None) -> float:
    """Return the radius (m) of a sphere about the shape's origin that holds it.

    Shapes: box (size x y z), cylinder (radius, length), sphere (radius), mesh (vertices).
    """
    if kind == 'box':
        return 0.5 * float(np.linalg.norm(params))
    if kind == 'cylinder':
        return float(np.hypot(params[0], params[1] / 2))
    if kind == 'sphere':
        return float(params[0])
    return float(np.max(np.linalg.norm(vertices, axis=1)))


class LinkBody:
    """The fcl objects of one link, with their local poses and bounding spheres.

    ``centres`` (S,3) may be a view into the collider's array of every shape centre.
    """

    def __init__(self, name: str, shapes: list[CollisionShape], shrink: float,
                 centres: np.ndarray | None = None) -> None:
        self.name = name
        self.objects = [fcl.CollisionObject(_fcl_geometry(s, shrink)) for s in shapes]
        self.origins = [s.origin for s in shapes]
        self.radii = np.array([bounding_radius(s.kind, s.params, s.vertices) for s in shapes])
        self.centres = np.zeros((len(shapes), 3)) if centres is None else centres

    def place(self, pose: np.ndarray) -> None:
        """Set the fcl transforms and bounding-sphere centres (S,3) for link pose ``pose``."""
        for i, (obj, origin) in enumerate(zip(self.objects, self.origins)):
            m = pose @ origin
            obj.setTransform(fcl.Transform(m[:3, :3], m[:3, 3]))
            self.centres[i] = m[:3, 3]


_PairPlan = tuple[LinkBody, np.ndarray, np.ndarray, list[LinkBody]]


class HandCollider:
    """Collision queries of one hand against one object (an fcl CollisionObject).

    fcl reports surfaces that cross; a link wholly inside the object crosses none. With
    ``enclosed`` (points (N,3), object frame -> (N,) bool: inside a closed part), a link
    clear of the surface whose shape centre is enclosed is a hit too.
    """

    def __init__(self, hand: HandModel, obj: fcl.CollisionObject,
                 contact_tolerance: float = 1e-3,
                 enclosed: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        self.hand, self.obj, self.enclosed = hand, obj, enclosed
        tips = {f.pad_link for f in hand.fingers}
        shaped = [n for n in hand.urdf.links if hand.urdf.shapes.get(n)]
        self.centres = np.zeros((sum(len(hand.urdf.shapes[n]) for n in shaped), 3))
        self.bodies: dict[str, LinkBody] = {}
        self._slices: dict[str, slice] = {}
        start = 0
        for name in shaped:
            shapes = hand.urdf.shapes[name]
            self._slices[name] = slice(start, start + len(shapes))
            self.bodies[name] = LinkBody(name, shapes, contact_tolerance if name in tips else 0.0,
                                         self.centres[self._slices[name]])
            start += len(shapes)
        self.radii = np.concatenate([b.radii for b in self.bodies.values()])
        finger_links = {link for f in hand.fingers for link in f.links}
        self.palm_links = [n for n in self.bodies if n not in finger_links]
        self.finger_links = [[n for n in f.links if n in self.bodies] for f in hand.fingers]
        self._request = fcl.CollisionRequest()
        urdf = hand.urdf
        # Links joined by a joint are never tested against each other (MoveIt's
        # "adjacent" rule): their shapes meet at the joint by design.
        self.adjacent = {frozenset((urdf.joint_parent[j], urdf.joint_child[j]))
                         for j in urdf.joint_child}
        self.ignored = self._touching_pairs() | self.adjacent
        self._plans: dict[tuple[int, tuple[int, ...]], list[_PairPlan]] = {}

        self._palm_index = self._shape_index(self.palm_links)
        self._finger_index = [self._shape_index(links) for links in self.finger_links]

    def _shape_index(self, links: list[str]) -> np.ndarray:
        """Return the indices into ``centres`` of the shapes of ``links``."""
        return np.concatenate([np.arange(self._slices[n].start, self._slices[n].stop)
                               for n in links]) if links else np.zeros(0, int)

    def _touching_pairs(self) -> set[frozenset[str]]:
        """Link pairs in contact in the rest or open configuration: adjacent, not tested."""
        ignored = set()
        for q in (self.hand.rest_q, self.hand.open_q):
            poses = self.hand.link_poses(q)
            for name, body in self.bodies.items():
                body.place(poses[name])
            for a, b in itertools.combinations(self.bodies, 2):
                if self._pair_collides(self.bodies[a], self.bodies[b]):
                    ignored.add(frozenset((a, b)))
        return ignored

    def _pair_collides(self, a: LinkBody, b: LinkBody) -> bool:
        for oa in a.objects:
            for ob in b.objects:
                if fcl.collide(oa, ob, self._request, fcl.CollisionResult()):
                    return True
        return False

    def _hits_object(self, body: LinkBody) -> bool:
        for o in body.objects:
            if fcl.collide(o, self.obj, self._request, fcl.CollisionResult()):
                return True
        return False

    def _inside(self, index: np.ndarray) -> bool:
        """Whether a shape centre (``index`` into ``centres``) lies in the enclosed space."""
        return self.enclosed is not None and bool(self.enclosed(self.centres[index]).any())

    def palm_collides(self, palm_pose: np.ndarray, poses: dict[str, np.ndarray]) -> bool:
        """Whether a link that no finger moves hits the object (hand at ``palm_pose``)."""
        for name in self.palm_links:
            self.bodies[name].place(palm_pose @ poses[name])
            if self._hits_object(self.bodies[name]):
                return True
        return self._inside(self._palm_index)

    def _pair_plan(self, finger: int, placed: tuple[int, ...]) -> list[_PairPlan]:
        """List, per link of ``finger``, the shapes it may hit; cached per (finger, placed).

        Each entry: the link, the other shapes' indices into ``centres``, the squared
        sums of bounding radii with each of its shapes, and each other shape's link.
        Others are the palm links, the links of the ``placed`` fingers and the finger's
        own later links (a long finger curling onto itself), less the ignored pairs
        (adjacent, or touching at rest or open).
        """
        key = (finger, placed)
        if key not in self._plans:
            others = list(self.palm_links)
            for p in placed:
                others += self.finger_links[p]
            own = self.finger_links[finger]
            plan = []
            for i, name in enumerate(own):
                body = self.bodies[name]
                partners = [o for o in others + own[i + 1:]
                            if frozenset((name, o)) not in self.ignored]
                index = self._shape_index(partners)
                owners = [self.bodies[o] for o in partners for _ in self.bodies[o].objects]
                reach = (body.radii[:, None] + self.radii[index][None]) ** 2
                plan.append((body, index, reach, owners))
            self._plans[key] = plan
        return self._plans[key]

    def finger_collides(self, palm_pose: np.ndarray, poses: dict[str, np.ndarray],
                        finger: int, placed: list[int]) -> bool:
        """Tell whether a finger collides.

        Finger ``finger`` (its links at ``poses``, root frame) is tested against the
        object first (the usual hit), then the palm links, the links of the ``placed``
        fingers and its own non-adjacent links (bounding spheres, then fcl).
        """
        plan = self._pair_plan(finger, tuple(placed))
        for body, _, _, _ in plan:
            body.place(palm_pose @ poses[body.name])
            if self._hits_object(body):
                return True
        if self._inside(self._finger_index[finger]):
            return True
        for body, index, reach, owners in plan:
            if not len(index):
                continue
            diff = body.centres[:, None, :] - self.centres[index][None]
            near = np.einsum('ijk,ijk->ij', diff, diff) <= reach
            if not near.any():
                continue
            for other in {owners[j].name: owners[j] for j in np.flatnonzero(near.any(axis=0))
                          }.values():
                if self._pair_collides(body, other):
                    return True
        return False
