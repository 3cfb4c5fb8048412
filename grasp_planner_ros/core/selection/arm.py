"""Arm reachability for online selection (paper 3.7): IK of the hand mount, collisions.

An arm description (YAML: ``urdf``, ``tip_link`` where the hand root link is attached,
``mount`` = x y z roll pitch yaw of the hand root in the tip link frame, ``ik_seeds``)
gives a pinocchio model. ``reach`` solves the 6-D IK of the tip link for a palm pose
(damped least squares on the SE(3) log error, several deterministic seeds, joint
limits) and checks the arm links against the environment with python-fcl (and against a
depth camera's obstacle points, scene_cloud.py). The base is
either fixed or sampled in a ring around the object (the paper's strategy), facing it.
Poses are 4x4 matrices in the world frame, metres.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import fcl
import numpy as np
import pinocchio as pin
import yaml
from scipy.spatial.transform import Rotation

from ..base.errors import PlannerInputError
from ..base.resources import SHIPPED_ARMS, resolve_shipped
from ..hand.urdf import read_urdf
from ..search.models.collision import LinkBody
from .environment import Environment
from .scene_cloud import point_shapes


@dataclass
class Reach:
    """A solution: arm joint values (rad, model order) and the base pose used."""

    q: np.ndarray
    base: np.ndarray


class ArmModel:
    """A serial arm that carries the hand."""

    def __init__(self, path: str | Path) -> None:
        path = resolve_shipped(SHIPPED_ARMS, path)
        where = str(path)
        try:
            doc = yaml.safe_load(Path(path).read_text())
        except OSError as exc:
            raise PlannerInputError(where, f'cannot read arm description: {exc.strerror}')
        except yaml.YAMLError as exc:
            raise PlannerInputError(where, f'malformed YAML: {exc}'.replace('\n', ' '))
        if not isinstance(doc, dict) or 'urdf' not in doc or 'tip_link' not in doc:
            raise PlannerInputError(where, "an arm description needs 'urdf' and 'tip_link'")
        urdf = (Path(path).parent / doc['urdf']).resolve()
        self.urdf = read_urdf(urdf)
        self.model = pin.buildModelFromXML(urdf.read_text())
        self.data = self.model.createData()
        if doc['tip_link'] not in self.urdf.links:
            raise PlannerInputError(where, f"tip_link {doc['tip_link']!r} is not a link of "
                                    f'{urdf.name}')
        self.tip = self.model.getFrameId(doc['tip_link'])
        mount = [float(v) for v in doc.get('mount', [0, 0, 0, 0, 0, 0])]
        if len(mount) != 6 or not all(math.isfinite(v) for v in mount):
            raise PlannerInputError(where, 'mount must be 6 numbers: x y z roll pitch yaw')
        m = np.eye(4)
        m[:3, :3] = Rotation.from_euler('xyz', mount[3:]).as_matrix()
        m[:3, 3] = mount[:3]
        self.mount_inv = np.linalg.inv(m)   # hand root -> tip link
        self.seeds = int(doc.get('ik_seeds', 8))
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        rng = np.random.default_rng(0)
        self._seeds = [np.clip(np.zeros(self.model.nq), lo, hi)] + \
            [rng.uniform(lo, hi) for _ in range(max(self.seeds - 1, 0))]
        # Links rigidly fixed to the base (its mount on the floor or table) are not
        # collision-checked: standing on its support is not a collision.
        moving = self.urdf.descendants({child for joint, child in self.urdf.joint_child.items()
                                        if self.urdf.joint_type[joint] != 'fixed'})
        self.bodies = [LinkBody(n, self.urdf.shapes[n], 0.0) for n in self.urdf.links
                       if self.urdf.shapes.get(n) and n in moving]
        self._point_shapes = point_shapes(
            [shape for body in self.bodies for shape in self.urdf.shapes[body.name]],
            np.concatenate([b.radii for b in self.bodies]) if self.bodies else np.zeros(0))
        self._request = fcl.CollisionRequest()
        # Upper bound (m) on the tip distance from the base: the sum of joint offsets
        # and the last joint-to-tip offset (computed once; ``reach`` tests it per base).
        pin.framesForwardKinematics(self.model, self.data, np.zeros(self.model.nq))
        offsets = sum(float(np.linalg.norm(p.translation)) for p in self.model.jointPlacements)
        last = self.data.oMi[self.model.njoints - 1].translation
        self._max_reach = offsets + float(np.linalg.norm(self.data.oMf[self.tip].translation
                                                         - last))

    def ik(self, target: np.ndarray, tol: float = 1e-3, iterations: int = 60
           ) -> np.ndarray | None:
        """Solve for joint values placing the tip link at ``target`` (base frame); or None."""
        goal = pin.SE3(target[:3, :3], target[:3, 3])
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        for seed in self._seeds:
            q = seed.copy()
            for _ in range(iterations):
                pin.forwardKinematics(self.model, self.data, q)
                pin.updateFramePlacement(self.model, self.data, self.tip)
                err = pin.log6(self.data.oMf[self.tip].actInv(goal)).vector
                if np.linalg.norm(err[:3]) < tol and np.linalg.norm(err[3:]) < 10 * tol:
                    return q
                jac = pin.computeFrameJacobian(self.model, self.data, q, self.tip, pin.LOCAL)
                step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
                q = np.clip(q + step, lo, hi)
        return None

    def collides(self, q: np.ndarray, base: np.ndarray, env: Environment) -> bool:
        """Whether an arm link hits an obstacle (arm at ``q``, base at ``base``)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        placed = []
        for body in self.bodies:
            pose = base @ self.data.oMf[self.model.getFrameId(body.name)].homogeneous
            body.place(pose)
            placed += [pose @ origin for origin in body.origins]
            for o in body.objects:
                for e in env.objects:
                    if fcl.collide(o, e, self._request, fcl.CollisionResult()):
                        return True
        return env.cloud is not None and bool(placed) and \
            env.cloud.hits(np.array(placed)[None], self._point_shapes)

    def reach(self, palm_world: np.ndarray, bases: list[np.ndarray], env: Environment,
              deadline: float | None = None) -> Reach | None:
        """Return the first base (in order) from which the arm reaches the palm cleanly.

        ``deadline`` (time.monotonic seconds): stop trying bases once it has passed.
        """
        for base in bases:
            if deadline is not None and time.monotonic() > deadline:
                return None
            target = np.linalg.inv(base) @ palm_world @ self.mount_inv
            if np.linalg.norm(target[:3, 3]) > self._max_reach:
                continue
            q = self.ik(target)
            if q is not None and not self.collides(q, base, env):
                return Reach(q, base)
        return None


def ring_bases(centre: np.ndarray, r_min: float, r_max: float, count: int,
               height: float = 0.0, seed: int = 0) -> list[np.ndarray]:
    """Sample ``count`` base poses in a ring around ``centre``, facing it.

    Uniform by area, at ``height``; deterministic for a seed.
    """
    if not (0 <= r_min <= r_max) or count <= 0:
        raise PlannerInputError('base ring', f'needs 0 <= r_min <= r_max and count > 0, got '
                                f'{r_min}, {r_max}, {count}')
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        r = math.sqrt(rng.uniform(r_min ** 2, r_max ** 2))
        a = rng.uniform(0, 2 * math.pi)
        m = np.eye(4)
        m[:3, 3] = [centre[0] + r * math.cos(a), centre[1] + r * math.sin(a), height]
        m[:3, :3] = Rotation.from_euler('z', a + math.pi).as_matrix()
        out.append(m)
    return out
