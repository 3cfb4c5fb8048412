"""The two baselines the planner is measured against, on the same frames and checks.

(a) Brute force: finger IK for every surface sample (no workspace spheres, no tree;
    only a reach check from the finger base), IK seeded at rest; among the solved
    samples the same preference as the planner (force-axis alignment and opposition)
    picks the order in which collisions are tested.
(b) Close until contact (GraspIt!-style): from the open configuration each finger's
    flexion joints turn at the same speed in 2 degree steps, with a collision test
    per step; the first fingertip touch is refined by bisection and the contact is
    the closest mesh point. A link other than the tip touching first stops the finger.
Both return contacts as (finger index, point, outward normal, curvature score,
whether the sharp-edge filter keeps it), in the object frame (m).
"""
from __future__ import annotations

import fcl
import numpy as np
import trimesh

from grasp_planner_ros.core.objects.sharp_edges import distance_to_segments, sharp_edges
from grasp_planner_ros.core.quality.filters import clear_of_sharp_edges, force_axis
from grasp_planner_ros.core.search.planner import Planner

Contact = tuple[int, np.ndarray, np.ndarray, float, bool]


def _sample_contact(planner: Planner, fi: int, s: int) -> Contact:
    smp = planner.obj.samples
    return (fi, smp.points[s], smp.normals[s], float(smp.curvature_score[s]),
            bool(planner.clear[s]))


def planner_contacts(planner: Planner, frame: int):
    """The planner's own Algorithm 2 on one frame, as (q, contacts) or None."""
    found = planner.search.search(frame, planner.frames.palm_pose(frame))
    if found is None:
        return None
    return found.q, [_sample_contact(planner, fi, s) for fi, s in found.contacts]


class BruteForce:
    """Baseline (a)."""

    def __init__(self, planner: Planner) -> None:
        self.p = planner
        hand = planner.hand
        self.bases, self.reach = [], []
        for f, w in zip(hand.fingers, planner.workspaces):
            jid = hand.model.getJointId(f.joints[0])
            hand.tip_position(hand.rest_q, f)
            base = hand.data.oMi[jid].translation.copy()
            self.bases.append(base)
            self.reach.append(float(np.max(np.linalg.norm(w.reach.points - base, axis=1))))
        self.smooth = np.flatnonzero(planner.clear)

    def contacts(self, frame: int):
        """Run the brute-force search on one frame: (q, contacts) or None."""
        p, hand, col = self.p, self.p.hand, self.p.collider
        pose = p.frames.palm_pose(frame)
        rot, trans = pose[:3, :3], pose[:3, 3]
        if col.palm_collides(pose, hand.rest_q):
            return None
        q = hand.rest_q.copy()
        contacts, placed, thumb_push = [], [], p.search.fingers_push
        normals = p.obj.samples.normals
        for fi, f in enumerate(hand.fingers):
            offsets = p.obj.tree(f.tip_radius).data[self.smooth]
            targets = (offsets - trans) @ rot
            near = np.linalg.norm(targets - self.bases[fi], axis=1) <= self.reach[fi]
            solved = []
            for k in np.flatnonzero(near):
                sol = hand.finger_ik(q, f, targets[k], hand.rest_q[f.cols])
                if sol is None:
                    continue
                trial = hand.with_finger(q, f, sol)
                inverted = -(normals[self.smooth[k]] @ rot)
                cos = float(force_axis(hand, trial, f) @ inverted)
                if cos >= p.search.finder.min_cos:
                    solved.append((-(cos - inverted @ thumb_push), int(self.smooth[k]), trial))
            solved.sort(key=lambda item: item[0])
            chosen = None
            for _, s, trial in solved:
                if not col.finger_collides(pose, trial, fi, placed):
                    chosen = (s, trial)
                    break
            if chosen is None:
                if fi == 0:
                    return None
                trial = hand.with_finger(q, f, hand.rest_q[f.cols])
                if col.finger_collides(pose, trial, fi, placed):
                    return None
                q = trial
            else:
                q = chosen[1]
                contacts.append(_sample_contact(p, fi, chosen[0]))
                if fi == 0:
                    thumb_push = -(normals[chosen[0]] @ rot)
            placed.append(fi)
        return (q, contacts) if len(contacts) >= 3 else None


class CloseUntilContact:
    """Baseline (b)."""

    def __init__(self, planner: Planner, step_deg: float = 2.0) -> None:
        self.p = planner
        self.step = np.radians(step_deg)
        mesh = planner.obj.mesh
        self.edges = sharp_edges(mesh, planner.params.sharp_angle_deg)
        self.proximity = trimesh.proximity.ProximityQuery(mesh)
        bvh = fcl.BVHModel()
        bvh.beginModel(len(mesh.vertices), len(mesh.faces))
        bvh.addSubModel(mesh.vertices, mesh.faces)
        bvh.endModel()
        self.object = fcl.CollisionObject(bvh, fcl.Transform())

    def _touch(self, pose, q, fi, placed) -> str:
        """'free', 'tip' (only the fingertip touches the object) or 'blocked'."""
        hand, col = self.p.hand, self.p.collider
        f = hand.fingers[fi]
        centre = pose[:3, :3] @ hand.tip_position(q, f) + pose[:3, 3]  # object frame
        full = fcl.CollisionObject(fcl.Sphere(f.tip_radius), fcl.Transform(centre))
        touching = fcl.collide(full, self.object, fcl.CollisionRequest(), fcl.CollisionResult())
        if col.finger_collides(pose, q, fi, placed):
            return 'blocked'
        return 'tip' if touching else 'free'

    def contacts(self, frame: int):
        """Close each finger in turn on one frame: (q, contacts) or None."""
        p, hand, mesh = self.p, self.p.hand, self.p.obj.mesh
        pose = p.frames.palm_pose(frame)
        if p.collider.palm_collides(pose, hand.rest_q):
            return None
        q = hand.open_q.copy()
        contacts, placed = [], []
        for fi, f in enumerate(hand.fingers):
            flex = f.cols[f.flex]
            state = self._touch(pose, q, fi, placed)
            if state != 'free':
                return None
            last = q.copy()
            while True:
                nxt = last.copy()
                nxt[flex] = np.minimum(nxt[flex] + self.step, hand.upper[flex])
                hand.apply_mimic(nxt)
                if np.allclose(nxt, last):
                    break
                state = self._touch(pose, nxt, fi, placed)
                if state == 'free':
                    last = nxt
                    continue
                if state == 'tip':
                    lo, hi = last, nxt
                    for _ in range(8):
                        mid = 0.5 * (lo + hi)
                        hand.apply_mimic(mid)
                        if self._touch(pose, mid, fi, placed) == 'free':
                            lo = mid
                        else:
                            hi = mid
                    last = lo
                    centre = pose[:3, :3] @ hand.tip_position(last, f) + pose[:3, 3]
                    point, _, tri = self.proximity.on_surface([centre])
                    normal = mesh.face_normals[tri[0]]
                    bary = trimesh.triangles.points_to_barycentric(mesh.triangles[tri], point)[0]
                    curv = float(p.obj.vertex_curvature[mesh.faces[tri[0]]] @ bary)
                    sharp = distance_to_segments(point, self.edges)
                    # The flat-patch answer of the nearest sample (filters.py).
                    flat = p.obj.flat_patches(p.sharp_distance)[
                        p.obj.tree(0.0).query(point[0])[1]]
                    clear = clear_of_sharp_edges(sharp, np.array([flat]), p.sharp_distance)
                    contacts.append((fi, point[0], normal, 1.0 - curv, bool(clear[0])))
                break
            q = last
            placed.append(fi)
        return (q, contacts) if len(contacts) >= 3 else None
