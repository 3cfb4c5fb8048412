"""A finger as the planner uses it: its joints, limits, closing signs and fingertip model.

Built by HandModel (model.py), which fills ``closing`` (closing_signs.py) and ``tip``
(fingertip.py); every lower module that handles one finger takes this type.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fingertip import TipModel


@dataclass
class Finger:
    """A finger as the planner uses it.

    ``cols``: indices in ``q`` of its actuated joints; ``select``: nq x k matrix
    mapping actuated velocities to all joint velocities (mimics included);
    ``flex``: indices (into the actuated joints) of the flexion joints, i.e. all
    but the abduction joint; ``closing``: per actuated joint, +1 or -1, the sign of
    the motion that closes the finger (0 for the abduction joint);
    ``lower``/``upper``: actuated joint limits (rad). ``tip``: the fingertip sphere
    (fingertip.py) in the ``tip_link`` frame; ``tip_frame``: the pinocchio frame at its
    centre; ``pad_link``: the link whose collision geometry the tip model stands for
    (the tip link, or the first link above it over fixed joints that has geometry: a
    tip frame placed on the pad or at the end of the finger has none of its own).
    """

    name: str
    joints: tuple[str, ...]
    cols: np.ndarray
    select: np.ndarray
    flex: np.ndarray
    closing: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    tip_link: str
    links: tuple[str, ...]
    tip: TipModel | None = None
    tip_frame: int = -1
    pad_link: str = ''

    @property
    def low_dof(self) -> bool:
        """Whether it has fewer actuated joints than its tip centre has coordinates (3).

        Its tip then runs on a curve or a surface and cannot be put on an arbitrary
        point: the reach map and the contact search treat it apart (workspace.py,
        contacts.py).
        """
        return len(self.cols) < 3

    @property
    def tip_radius(self) -> float:
        """Fingertip sphere radius (m)."""
        assert self.tip is not None
        return self.tip.radius

    def tip_centre(self, tip_pose: np.ndarray) -> np.ndarray:
        """Return the sphere centre (3,) for a 4x4 pose of the tip link (same frame, m)."""
        assert self.tip is not None
        return tip_pose[:3, :3] @ self.tip.centre + tip_pose[:3, 3]
