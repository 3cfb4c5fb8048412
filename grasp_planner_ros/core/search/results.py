"""What the search hands on: a grasp that passed every stage, and the progress callback.

Shared by the planner (planner.py) and its frame workers (frame_workers.py), which sits
below it.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..quality import ranking

Progress = Callable[[int, int, int], None]  # (frames done, frames total, grasps so far)


@dataclass
class Candidate:
    """A grasp that passed every stage: frame, palm pose, q, kept contacts, scores.

    ``contacts``: (finger index, surface sample) per contact; ``links``: the link touching
    at each (the finger's pad link for a fingertip contact).
    """

    frame: int
    palm_pose: np.ndarray
    q: np.ndarray
    contacts: list[tuple[int, int]]
    scores: list[float]
    peak_force: float = float('inf')
    links: list[str] = field(default_factory=list)

    def quality(self, ranking_name: str) -> float:
        """Return the ranking quality of this candidate (ranking.py), 'robust' or 'paper'."""
        if ranking_name == 'paper':
            return ranking.quality(self.scores)
        return ranking.robust_quality(self.scores, self.peak_force)
