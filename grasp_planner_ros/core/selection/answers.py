"""What a selection answers: the valid grasps (world frame) and why the others were not.

``SelectedGrasp`` is one grasp as the selection chose it (its pre-grasp opening named by
``opening_name``), ``Selection`` the answer; both give the JSON a script executes
(``to_dict``: world frame, metres, radians, quaternions x y z w).
"""
from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from ..lists.grasp_list import Grasp
from ..lists.poses import grasp_palm_pose
from .arm import Reach


@dataclass
class SelectedGrasp:
    """A grasp valid in the scene: its rank in the list, palm pose (world 4x4), joints.

    ``grasp`` is the listed grasp (object frame) with the pre-grasp posture the selection
    chose; ``arm`` the arm's joints and base when an arm was asked for.
    """

    rank: int
    palm_pose: np.ndarray
    grasp: Grasp
    arm: Reach | None = None
    opening: str = 'listed'  # which pre-grasp: opening_name()
    cloud_clearance: float | None = None  # m: set where clear of the cloud only this near
    pick_checked: bool = False  # picked in the simulation before it was answered (picking/)
    moved_fingers: list[str] = field(default_factory=list)  # free fingers moved (free_fingers.py)

    def world_grasp(self) -> Grasp:
        """Return the grasp with its contacts (points, normals) and approach in the world frame.

        The object's world pose is the selected palm pose times the inverse of the
        listed one; the palm pose itself stays the listed one (``palm_pose`` is world).
        """
        g = self.grasp
        obj = self.palm_pose @ np.linalg.inv(grasp_palm_pose(g))
        rot, shift = obj[:3, :3], obj[:3, 3]
        return dataclasses.replace(
            g, contacts=[dataclasses.replace(c, position=(rot @ c.position + shift).tolist(),
                                             normal=(rot @ c.normal).tolist())
                         for c in g.contacts],
            approach=None if g.approach is None else {
                **g.approach, 'direction': (rot @ g.approach['direction']).tolist()})

    def to_dict(self, arm_joint_names: list[str] | None = None) -> dict:
        """Return what the service answers for this grasp, as JSON (world frame, m, rad).

        The palm pose (position, quaternion x y z w), the pre-grasp palm pose (where the
        straight approach starts), the joint names and the three postures to execute in
        order (pre-grasp: the one the selection checked; grasp; squeeze), the approach,
        the contacts, and with an arm its joint values and base pose.
        """
        g = self.world_grasp()
        pre_palm = self.palm_pose.copy()
        if g.approach is not None:
            pre_palm[:3, 3] -= np.asarray(g.approach['direction']) * \
                float(g.approach.get('distance', 0.0))
        out = {'rank': g.rank, 'quality': g.quality, 'palm_pose': _pose_dict(self.palm_pose),
               'pre_grasp_palm_pose': _pose_dict(pre_palm),
               'joint_names': list(g.joint_names), 'pre_grasp_opening': self.opening,
               'cloud_clearance': self.cloud_clearance, 'pick_checked': self.pick_checked,
               'moved_fingers': list(self.moved_fingers),
               'pre_grasp_positions': g.pre_grasp_positions,
               'grasp_positions': list(g.joint_positions),
               'squeeze_positions': g.squeeze_positions, 'approach': g.approach,
               'contacts': [{'finger': c.finger, 'link': c.link, 'position': list(c.position),
                             'normal': list(c.normal)} for c in g.contacts]}
        if self.arm is not None:
            out['arm'] = {'joint_names': list(arm_joint_names or []),
                          'positions': self.arm.q.tolist(),
                          'base_pose': _pose_dict(self.arm.base)}
        return out


def opening_name(toward_open: float | None = None, of_listed: float | None = None) -> str:
    """Name how a chosen pre-grasp relates to the listed one, in words a script can test.

    'listed'; 'open 0.25' .. 'open 1' (that fraction of the way from the listed pre-grasp
    to the hand's open posture); 'lesser 0.5', 'lesser 0.25' (that fraction of the
    listed opening from the grasp posture).
    """
    if of_listed is not None:
        return f'lesser {of_listed:g}'
    return 'listed' if not toward_open else f'open {toward_open:g}'


def _pose_dict(m: np.ndarray) -> dict:
    """Return a 4x4 pose as {'position': [x, y, z] (m), 'orientation': [x, y, z, w]}."""
    return {'position': m[:3, 3].tolist(),
            'orientation': Rotation.from_matrix(m[:3, :3]).as_quat().tolist()}


@dataclass
class Selection:
    """Selected grasps (best first) and, per reason, how many grasps were rejected.

    ``stopped_early``: the deadline passed before ``max_count`` valid grasps were found
    or the list ran out; ``grasps`` holds the valid ones found until then. ``note``: what
    a person should know of the answer beyond the counts (why a pick check did not run).
    """

    grasps: list[SelectedGrasp] = field(default_factory=list)
    rejected: Counter = field(default_factory=Counter)
    examined: int = 0
    stopped_early: bool = False
    note: str = ''

    def summary(self, listed: int) -> str:
        """One line for a person: how many grasps are valid of the ``listed``, and why not.

        With none valid after the whole list, it says so first: the hand cannot pick
        the object where and as it lies (a pose no grasp of the list serves). Grasps
        clear of a cloud's points only at a lesser clearance (selector.py) are named.
        """
        counts = (f'{len(self.grasps)} valid grasps among the first {self.examined} of '
                  f'{listed}; rejected: {dict(self.rejected) or "none"}')
        tight = [s.cloud_clearance for s in self.grasps if s.cloud_clearance is not None]
        if tight:
            counts += (f'; the last {len(tight)} clear of the cloud\'s points by '
                       f'{min(tight) * 1000:g} mm only')
        moved = sum(1 for s in self.grasps if s.moved_fingers)
        if moved:
            counts += f'; {moved} with fingers that touch nothing moved out of the way'
        if self.note:
            counts += f'; {self.note}'
        if not self.grasps and not self.stopped_early:
            return f'no grasp: none of the {listed} listed grasps works here ({counts})'
        return counts

    def to_dict(self, arm_joint_names: list[str] | None = None) -> dict:
        """Return the selection as JSON: each selected grasp (SelectedGrasp.to_dict), counts."""
        return {'frame': 'world', 'examined': self.examined,
                'stopped_early': self.stopped_early, 'rejected': dict(self.rejected),
                'note': self.note,
                'grasps': [s.to_dict(arm_joint_names) for s in self.grasps]}
