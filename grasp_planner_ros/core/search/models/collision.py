"""Collision tests: the hand against the object and itself (planner), links for the scene.

HandCollider (the planner's test, about 30 000 per object) runs in C++: the hand's
collision shapes and the object mesh form one pinocchio GeometryModel (coal, the fcl
fork shipped with the ``pin`` wheel), so a finger placement is one call that computes
the link placements from the joint vector and tests every pair the finger may hit.
LinkBody (the online scene of selection/selector.py and arm.py) holds python-fcl objects.
The shapes of a fingertip link (spheres, boxes, cylinders; meshes by moving each vertex
inward along its normal) are tested shrunk by ``contact_tolerance`` (m) so that the tip
touching the surface at its contact is not a collision while a deeper penetration is.
Link pairs joined by a joint, or touching in the rest or open configuration, are never
tested against each other; every other pair is, the links of one finger among
themselves included. Poses are 4x4 matrices in metres: hand links in the root frame,
the hand (palm) in the object frame.
"""
from __future__ import annotations

import itertools
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import coal
import fcl
import numpy as np
import pinocchio as pin

from ...base.lazy import lazy_module
from ...hand.model import HandModel, fingertip_links
from ...hand.urdf import CollisionShape
from ...objects.model import InteriorGrid
from ...objects.supports import Support
from ._inside import EnclosedSpace

trimesh = lazy_module('trimesh')


def _shrunk_vertices(shape: CollisionShape, shrink: float) -> np.ndarray:
    """Mesh vertices moved inward by ``shrink`` (m) along their normals."""
    if shrink <= 0:
        return shape.vertices
    normals = trimesh.Trimesh(shape.vertices, shape.faces, process=False).vertex_normals
    return shape.vertices - shrink * normals


def fcl_mesh(vertices: np.ndarray, faces: np.ndarray) -> fcl.BVHModel:
    """Return a python-fcl triangle mesh (vertices (V,3) m, faces (F,3))."""
    bvh = fcl.BVHModel()
    bvh.beginModel(len(vertices), len(faces))
    bvh.addSubModel(vertices, faces)
    bvh.endModel()
    return bvh


def coal_mesh(vertices: np.ndarray, faces: np.ndarray) -> coal.BVHModelOBB:
    """Return a coal triangle mesh (vertices (V,3) m, faces (F,3)).

    Oriented boxes only: the planner asks collisions, never distances (which need the
    RSS volumes), and its finger tests run 27 % faster than with OBBRSS, same answers.
    """
    bvh = coal.BVHModelOBB()
    bvh.beginModel(len(faces), len(vertices))
    bvh.addVertices(np.asarray(vertices, dtype=float))
    bvh.addTriangles(np.asarray(faces, dtype=np.int32))
    bvh.endModel()
    return bvh


def _geometry(shape: CollisionShape, shrink: float, library: Any,
              mesh: Callable[[np.ndarray, np.ndarray], Any]) -> Any:
    """Return a shape's geometry, shrunk by ``shrink`` (m) on every side.

    ``library``: ``fcl`` or ``coal`` (the same Box, Cylinder and Sphere constructors);
    ``mesh``: its triangle-mesh builder (fcl_mesh, coal_mesh).
    """
    if shape.kind == 'box':
        return library.Box(*np.maximum(np.asarray(shape.params) - 2 * shrink, 1e-5))
    if shape.kind == 'cylinder':
        return library.Cylinder(max(shape.params[0] - shrink, 1e-5),
                                max(shape.params[1] - 2 * shrink, 1e-5))
    if shape.kind == 'sphere':
        return library.Sphere(max(shape.params[0] - shrink, 1e-5))
    return mesh(_shrunk_vertices(shape, shrink), shape.faces)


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
        self.objects = [fcl.CollisionObject(_geometry(s, shrink, fcl, fcl_mesh)) for s in shapes]
        self.origins = [s.origin for s in shapes]
        self.radii = np.array([bounding_radius(s.kind, s.params, s.vertices) for s in shapes])
        self.centres = np.zeros((len(shapes), 3)) if centres is None else centres

    def place(self, pose: np.ndarray) -> None:
        """Set the fcl transforms and bounding-sphere centres (S,3) for link pose ``pose``."""
        for i, (obj, origin) in enumerate(zip(self.objects, self.origins)):
            m = pose @ origin
            obj.setTransform(fcl.Transform(m[:3, :3], m[:3, 3]))
            self.centres[i] = m[:3, 3]


def _fresh_guesses(data: pin.GeometryData) -> pin.GeometryData:
    """Make every collision test start GJK from coal's default guess, not the last result.

    pinocchio's requests reuse the previous GJK result as the next initial guess, so a
    test that is borderline at the solver's tolerance (1e-6 m) could answer differently
    after another history of tests: one grasp of the horse's 206 depended on which frame
    a worker's chunk started at.
    """
    with warnings.catch_warnings():  # coal marks the flag deprecated, and still obeys it
        warnings.simplefilter('ignore', DeprecationWarning)
        for request in data.collisionRequests:
            request.enable_cached_gjk_guess = False
            request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
            request.enable_contact = False
    return data


class HandCollider:
    """Collision queries of one hand against one object mesh (object frame, m).

    Collision pairs: each finger link against the object, the palm links, the links of
    the fingers placed before it and its own non-adjacent later links; each palm link
    against the object. A query activates the pairs of its (finger, placed fingers) in
    a GeometryData of its own (built on first use) and stops at the first hit; the
    object pairs come first (the usual hit). Surfaces that cross are hits; a link wholly
    inside the object crosses none, so with ``interior`` (the object's enclosed voxels,
    ObjectModel.interior) a link clear of the surface whose shape centre is enclosed is
    a hit too (that test compiled: inside.cpp).
    ``supports``: tables the object may rest on (objects/supports.py), each a solid
    half-space fixed to the object, raised by ``clearance`` (m); while ``support`` is the
    index of one, every query also tests each of its links against that table. The
    fingertips (hand/model.fingertip_links) are tested against it lowered by ``press``
    (m): how far a grasp posture may put a fingertip below the table
    (PlannerParams.table_press).
    """

    def __init__(self, hand: HandModel, mesh: trimesh.Trimesh, contact_tolerance: float = 1e-3,
                 interior: InteriorGrid | None = None,
                 supports: Sequence[Support] = (), clearance: float = 0.0,
                 press: float = 0.0) -> None:
        self.hand = hand
        self._interior = None if interior is None else EnclosedSpace(
            interior.values.ravel().astype(np.uint8), np.array(interior.values.shape),
            interior.origin, interior.voxel)
        self.support: int | None = None
        model, urdf = hand.model, hand.urdf
        tips = {f.pad_link for f in hand.fingers}
        pressing = fingertip_links(hand)
        self.geometry = pin.GeometryModel()
        self.object = self.geometry.addGeometryObject(pin.GeometryObject(
            'object', 0, 0, pin.SE3.Identity(), coal_mesh(mesh.vertices, mesh.faces)))
        self.tables = [self.geometry.addGeometryObject(pin.GeometryObject(
            f'support/{k}', 0, 0, pin.SE3.Identity(),
            coal.Halfspace(np.asarray(s.up, dtype=float), s.height + clearance)))
            for k, s in enumerate(supports)]
        # The tables the fingertips are tested against (the same ones without a press).
        self.tip_tables = [self.geometry.addGeometryObject(pin.GeometryObject(
            f'support/{k}/pressed', 0, 0, pin.SE3.Identity(),
            coal.Halfspace(np.asarray(s.up, dtype=float), s.height + clearance - press)))
            for k, s in enumerate(supports)] if press else self.tables
        # What moves with the object: itself and its tables (placed together).
        self._fixed = [self.object] + self.tables + (self.tip_tables if press else [])
        self.shapes_of: dict[str, list[int]] = {}
        self._tip_shapes: set[int] = set()
        for name in urdf.links:
            if not urdf.shapes.get(name):
                continue
            frame_id = model.getFrameId(name)
            frame = model.frames[frame_id]
            shrink = contact_tolerance if name in tips else 0.0
            shapes = self.shapes_of[name] = [self.geometry.addGeometryObject(pin.GeometryObject(
                f'{name}/{k}', frame.parentJoint, frame_id,
                frame.placement * pin.SE3(shape.origin),
                _geometry(shape, shrink, coal, coal_mesh)))
                for k, shape in enumerate(urdf.shapes[name])]
            if name in pressing:
                self._tip_shapes.update(shapes)
        finger_links = {link for f in hand.fingers for link in f.links}
        self.palm_links = [n for n in self.shapes_of if n not in finger_links]
        self.finger_links = [[n for n in f.links if n in self.shapes_of] for f in hand.fingers]
        # Links joined by a joint are never tested against each other (MoveIt's
        # "adjacent" rule): their shapes meet at the joint by design.
        self.adjacent = {frozenset((urdf.joint_parent[j], urdf.joint_child[j]))
                         for j in urdf.joint_child}
        self._pair_index: dict[tuple[int, int], int] = {}
        for name in self.shapes_of:  # object pairs first: computeCollisions goes in order
            for g in self.shapes_of[name]:
                self._pair(g, self.object)
                for k in range(len(self.tables)):
                    self._pair(g, self._table(g, k))
        for a, b in itertools.combinations(self.shapes_of, 2):
            if frozenset((a, b)) not in self.adjacent:
                for ga in self.shapes_of[a]:
                    for gb in self.shapes_of[b]:
                        self._pair(ga, gb)
        self.data = model.createData()
        self.ignored = self._touching_pairs() | self.adjacent
        self._queries: dict[tuple, tuple[pin.GeometryData, np.ndarray]] = {}
        self._all_fingers = self._query([n for links in self.finger_links for n in links], [])
        self._object_at = b''

    def _table(self, shape: int, support: int) -> int:
        """Return the geometry of table ``support`` that ``shape`` meets (tips: pressed)."""
        return (self.tip_tables if shape in self._tip_shapes else self.tables)[support]

    def _pair(self, a: int, b: int) -> None:
        self._pair_index[(a, b)] = len(self.geometry.collisionPairs)
        self.geometry.addCollisionPair(pin.CollisionPair(a, b))

    def _touching_pairs(self) -> set[frozenset[str]]:
        """Link pairs in contact in the rest or open configuration: adjacent, not tested."""
        ignored = set()
        geometry = _fresh_guesses(self.geometry.createData())
        far = np.eye(4)
        far[:3, 3] = 1e6  # the object and the tables out of the way
        for g in self._fixed:
            self.geometry.geometryObjects[g].placement = pin.SE3(far)
        for q in (self.hand.rest_q, self.hand.open_q):
            pin.updateGeometryPlacements(self.hand.model, self.data, self.geometry, geometry, q)
            for a, b in itertools.combinations(self.shapes_of, 2):
                pairs = [self._pair_index.get((ga, gb)) for ga in self.shapes_of[a]
                         for gb in self.shapes_of[b]]
                if any(i is not None and pin.computeCollision(self.geometry, geometry, i)
                       for i in pairs):
                    ignored.add(frozenset((a, b)))
        return ignored

    def _query(self, links: list[str], partners: list[str], support: int | None = None
               ) -> tuple[pin.GeometryData, np.ndarray]:
        """Geometry data with the pairs of ``links`` against the object and ``partners``.

        And against table ``support`` (None: none). Also returns the shapes of ``links``
        (for the enclosed-space test). A link's partners exclude the ignored pairs and,
        within ``links``, each pair is tested once.
        """
        data, shapes = self._no_pairs(links)
        for i, name in enumerate(links):
            others = [o for o in partners + links[i + 1:]
                      if frozenset((name, o)) not in self.ignored]
            for g in self.shapes_of[name]:
                data.activateCollisionPair(self._pair_index[(g, self.object)])
                if support is not None:
                    data.activateCollisionPair(self._pair_index[(g, self._table(g, support))])
                for o in others:
                    for h in self.shapes_of[o]:
                        data.activateCollisionPair(self._pair_index[(min(g, h), max(g, h))])
        return data, shapes

    def _place_object(self, palm_pose: np.ndarray) -> None:
        """Put the object where it is seen from the hand at ``palm_pose`` (root frame)."""
        pose = np.asarray(palm_pose, dtype=float)
        key = pose.tobytes()
        if key != self._object_at:
            self._object_at = key
            rot, trans = pose[:3, :3], pose[:3, 3]
            placement = pin.SE3(rot.T, -rot.T @ trans)
            for g in self._fixed:
                self.geometry.geometryObjects[g].placement = placement

    def _collides(self, palm_pose: np.ndarray, q: np.ndarray,
                  query: tuple[pin.GeometryData, np.ndarray], inside: bool = True) -> bool:
        data, shapes = query
        self._place_object(palm_pose)
        pin.updateGeometryPlacements(self.hand.model, self.data, self.geometry, data, q)
        if pin.computeCollisions(self.geometry, data, True):
            return True
        return inside and self._inside(palm_pose, data, shapes)

    def _inside(self, palm_pose: np.ndarray, data: pin.GeometryData, shapes: np.ndarray
                ) -> bool:
        """Whether a shape's centre (placed in ``data``) lies in the space the object encloses."""
        return self._interior is not None and self._interior.holds(
            data, shapes, palm_pose[:3, :3], palm_pose[:3, 3])

    def palm_collides(self, palm_pose: np.ndarray, q: np.ndarray) -> bool:
        """Whether a link that no finger moves hits the object (hand at ``palm_pose``).

        ``q``: the hand's joint vector (rad; the palm links do not depend on the fingers').
        With a ``support`` set, a palm link in its table is a hit too.
        """
        key = ('palm', self.support)
        query = self._queries.get(key)
        if query is None:
            query = self._queries[key] = self._query(self.palm_links, [], self.support)
        return self._collides(palm_pose, q, query)

    def clears_support(self, palm_pose: np.ndarray, q: np.ndarray, support: int) -> bool:
        """Tell whether every link of the hand at ``q`` (rad, ``palm_pose``) misses a table.

        ``support``: the table's index among the collider's supports.
        """
        key = ('clear', support)
        query = self._queries.get(key)
        if query is None:
            links = self.palm_links + [n for f in self.finger_links for n in f]
            query = self._queries[key] = self._query_table(links, support)
        return not self._collides(palm_pose, q, query, inside=False)

    def _no_pairs(self, links: list[str]) -> tuple[pin.GeometryData, np.ndarray]:
        """Fresh geometry data with every pair inactive, and the shapes of ``links`` (int64)."""
        data = _fresh_guesses(self.geometry.createData())
        data.deactivateAllCollisionPairs()
        return data, np.array([g for n in links for g in self.shapes_of[n]], dtype=np.int64)

    def _query_table(self, links: list[str], support: int) -> tuple[pin.GeometryData, np.ndarray]:
        """Geometry data with only the pairs of ``links`` against table ``support``."""
        data, shapes = self._no_pairs(links)
        for g in shapes.tolist():
            data.activateCollisionPair(self._pair_index[(g, self._table(g, support))])
        return data, shapes

    def finger_collides(self, palm_pose: np.ndarray, q: np.ndarray, finger: int,
                        placed: list[int], inside: bool = True) -> bool:
        """Tell whether finger ``finger`` collides at joint vector ``q`` (rad).

        Tested against the object, the palm links, the links of the ``placed`` fingers
        and its own non-adjacent links, the hand at ``palm_pose`` (object frame).
        ``inside``: also whether one of its links lies wholly inside the object (no
        surface crossed); the contact search leaves that to fingers_inside, once per
        grasp.
        """
        return self._collides(palm_pose, q, self._finger_query(finger, placed), inside)

    def finger_query(self, palm_pose: np.ndarray, finger: int, placed: list[int]
                     ) -> pin.GeometryData:
        """Return finger_collides' geometry data, the object placed for ``palm_pose``.

        For the compiled candidate loop (contact_search/placer.cpp): it updates the
        placements and runs the active pairs itself, inside=False's test.
        """
        self._place_object(palm_pose)
        return self._finger_query(finger, placed)[0]

    def _finger_query(self, finger: int, placed: list[int]
                      ) -> tuple[pin.GeometryData, np.ndarray]:
        """Return the query of ``finger`` against object, palm, ``placed`` fingers, table."""
        key = (finger, tuple(placed), self.support)
        query = self._queries.get(key)
        if query is None:
            partners = list(self.palm_links)
            for p in placed:
                partners += self.finger_links[p]
            query = self._queries[key] = self._query(self.finger_links[finger], partners,
                                                     self.support)
        return query

    def fingers_inside(self, palm_pose: np.ndarray, q: np.ndarray) -> bool:
        """Whether a finger link at ``q`` (rad) lies wholly inside the object (palm_pose)."""
        if self._interior is None:
            return False
        self._place_object(palm_pose)
        data, shapes = self._all_fingers
        pin.updateGeometryPlacements(self.hand.model, self.data, self.geometry, data, q)
        return self._inside(palm_pose, data, shapes)
