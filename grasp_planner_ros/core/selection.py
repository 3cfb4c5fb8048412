"""Online grasp selection (paper 3.7): the best grasps that work where the object is.

The list is parsed best to worst. A grasp is kept when, with the object at its world
pose, the hand is collision-free with the environment in the grasp configuration and
along the straight pre-grasp approach: fingers in their open configuration, the palm
retreated by ``approach_distance`` (m) along the approach direction (palm origin
towards the grasp centre, in the palm frame) and moved back in ``approach_steps``
steps; with an arm, when the arm's IK reaches the palm pose from one of the candidate
base poses and the arm is collision-free (arm.py). Output poses are in the world
frame. Deterministic.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import fcl
import numpy as np
from scipy.spatial.transform import Rotation

from .arm import ArmModel, Reach
from .collision import LinkBody
from .environment import Environment
from .grasp_list import Grasp, GraspList
from .hand import HandModel


@dataclass
class SelectedGrasp:
    """A grasp valid in the scene: its rank in the list, palm pose (world 4x4), joints."""

    rank: int
    palm_pose: np.ndarray
    grasp: Grasp
    arm: Reach | None = None


@dataclass
class Selection:
    """Selected grasps (best first) and, per reason, how many grasps were rejected."""

    grasps: list[SelectedGrasp] = field(default_factory=list)
    rejected: Counter = field(default_factory=Counter)
    examined: int = 0


def _grasp_pose(g: Grasp) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(g.palm_pose['orientation']).as_matrix()
    m[:3, 3] = g.palm_pose['position']
    return m


class GraspSelector:
    """Checks the grasps of one list for one hand against environments."""

    def __init__(self, hand: HandModel, grasp_list: GraspList, approach_axis: np.ndarray,
                 approach_distance: float = 0.10, approach_steps: int = 8) -> None:
        self.hand, self.list = hand, grasp_list
        axis = np.asarray(approach_axis, dtype=float)
        self.axis = axis / np.linalg.norm(axis)
        self.distance, self.steps = float(approach_distance), int(approach_steps)
        self.bodies = [LinkBody(n, hand.urdf.shapes[n], 0.0) for n in hand.urdf.links
                       if hand.urdf.shapes.get(n)]
        self.open_poses = hand.link_poses(hand.open_q)
        self._request = fcl.CollisionRequest()

    def _hits(self, palm: np.ndarray, poses: dict[str, np.ndarray], env: Environment) -> bool:
        for body in self.bodies:
            body.place(palm @ poses[body.name])
            for o in body.objects:
                for e in env.objects:
                    if fcl.collide(o, e, self._request, fcl.CollisionResult()):
                        return True
        return False

    def select(self, object_pose: np.ndarray, env: Environment, max_count: int | None = None,
               arm: ArmModel | None = None, bases: list[np.ndarray] | None = None
               ) -> Selection:
        """Return the valid grasps in rank order for the object at ``object_pose`` (world)."""
        out = Selection()
        index = {n: i for i, n in enumerate(self.hand.joint_names)}
        for g in self.list.grasps:
            if max_count is not None and len(out.grasps) >= max_count:
                break
            out.examined += 1
            palm = object_pose @ _grasp_pose(g)
            q = self.hand.rest_q.copy()
            for name, value in zip(g.joint_names, g.joint_positions):
                q[index[name]] = value
            if self._hits(palm, self.hand.link_poses(q), env):
                out.rejected['grasp_collides'] += 1
                continue
            blocked = False
            for k in range(self.steps, -1, -1):
                back = np.eye(4)
                back[:3, 3] = -self.axis * self.distance * k / self.steps
                if self._hits(palm @ back, self.open_poses, env):
                    blocked = True
                    break
            if blocked:
                out.rejected['approach_collides'] += 1
                continue
            reach = None
            if arm is not None:
                reach = arm.reach(palm, bases or [np.eye(4)], env)
                if reach is None:
                    out.rejected['arm_unreachable'] += 1
                    continue
            out.grasps.append(SelectedGrasp(g.rank, palm, g, reach))
        return out
