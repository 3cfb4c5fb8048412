"""Candidate pools of the contact search: a finger's candidate contacts per frame.

A Pool holds one finger's candidates in one frame; a FramePools the pools of every
finger over a batch of frames at one grid position, as contacts.ContactSearch builds
them in one numpy pass. Positions and directions in the hand root frame (m).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# CandidateFinder.near_batch's entry per tip radius, over one or more frames at one
# position: sample indices (K,), candidate tip centres (K,3; root frame, m), inverted
# sample normals (K,3; root frame) and the frame of each within the batch (K,).
Near = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@dataclass
class Pool:
    """A finger's candidate contacts in one frame, unordered (ContactSearch.eligible).

    Surface sample indices (n,), target tip centres (n,3; root frame, m), reach-map
    seeds (n,), inverted sample normals (n,3; root frame), cosine of the seed's force
    axis with them (n,) and, in the sphere model, the sphere of each (n,; else None).
    """

    samples: np.ndarray
    targets: np.ndarray
    seeds: np.ndarray
    inverted: np.ndarray
    cos: np.ndarray
    sphere: np.ndarray | None

    def where(self, keep: np.ndarray) -> Pool:
        """Return the candidates where ``keep`` (n, bool) holds."""
        return Pool(self.samples[keep], self.targets[keep], self.seeds[keep],
                    self.inverted[keep], self.cos[keep],
                    None if self.sphere is None else self.sphere[keep])


class FramePools:
    """Every finger's pools for a batch of frames at one position (ContactSearch.frame_pools).

    Per finger, the Pool fields of all the batch's frames end to end, frame after
    frame, and where each frame's share begins: ``pool(k, finger)`` slices it out.
    """

    def __init__(self, pools: list[Pool], frame_of: list[np.ndarray], frames: int) -> None:
        self._pools = pools
        self._bounds = [np.searchsorted(f, np.arange(frames + 1)) for f in frame_of]

    def without(self, drop: np.ndarray) -> FramePools:
        """Return the pools less the candidates at the samples where ``drop`` (N bool) holds.

        Every frame keeps its other candidates in their order: pool(k, finger) of the
        result is pool(k, finger).where(~drop[samples]) of this batch, made in one pass.
        """
        out = FramePools([], [], 0)
        for pool, bounds in zip(self._pools, self._bounds):
            keep = ~drop[pool.samples]
            out._pools.append(pool.where(keep))
            out._bounds.append(np.concatenate([[0], np.cumsum(keep)])[bounds])
        return out

    def count(self, k: int, finger: int) -> int:
        """Return how many candidates the finger has in frame ``k`` of the batch."""
        bounds = self._bounds[finger]
        return int(bounds[k + 1] - bounds[k])

    def pool(self, k: int, finger: int) -> Pool:
        """Return the finger's pool in frame ``k`` of the batch."""
        p = self._pools[finger]
        a, b = self._bounds[finger][k:k + 2]
        return Pool(p.samples[a:b], p.targets[a:b], p.seeds[a:b], p.inverted[a:b],
                    p.cos[a:b], None if p.sphere is None else p.sphere[a:b])
