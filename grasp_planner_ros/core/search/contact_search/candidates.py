"""Candidate contacts of every finger per grasp frame (paper 3.5, Algorithm 2's queries).

The tree of fingertip-centre candidates (object samples pushed out by the tip radius)
is queried once per frame position with a ball holding every finger's reach in any
orientation, and the candidates are moved to the hand frames of all the orientations
at that position at once (frame_pools); each finger keeps the candidates its workspace
model holds:
- ``reach`` (default): voxels of the reach map (workspace.py), i.e. everything the
  fingertip reaches over its full joint ranges;
- ``spheres``: the paper's sphere set (Algorithm 1) only. It holds about half of the
  reachable space, and on the horse benchmark finds about 40 % fewer grasps than a
  brute-force search over every sample; the reach map comes within 10 %.
Candidates that the contact filters (filters.py) would remove are skipped before the
IK: those near a sharp edge, and those whose inverted normal is further than
``max_axis_angle_deg`` from the force axis at the reach-map seed (an estimate, hence
a margin over the filter's own threshold; the placement checks it exactly). The
contact search (contacts.py, placer.cpp) tries the rest best-aligned first (the thumb
also opposing the other fingers' push, the fingers opposing the thumb's contact; in the
sphere model ties go to the bigger sphere), at most ``max_candidates``.
"""
from __future__ import annotations

import numpy as np

from ...base.options import CONTACT_MODELS
from ...base.voxels import CoveringGrid
from ...hand.model import HandModel
from ...objects.model import ObjectModel
from ._candidates import FingerSeeds, ReachUnion, near_in_frames
from .pools import FramePools, Near, Pool
from ..models.workspace import FingerWorkspace, reach_union


class CandidateFinder:
    """Each finger's candidate contacts, frame by frame, for one hand and one object."""

    def __init__(self, hand: HandModel, obj: ObjectModel, workspaces: list[FingerWorkspace],
                 max_axis_angle_deg: float = 80.0,
                 clear: np.ndarray | None = None, model: str = 'reach',
                 centre: np.ndarray | None = None) -> None:
        if model not in CONTACT_MODELS:
            raise ValueError(f'contact model {model!r}: expected one of {CONTACT_MODELS}')
        self.hand, self.obj, self.ws = hand, obj, workspaces
        self.model = model
        self.min_cos = float(np.cos(np.radians(max_axis_angle_deg)))
        # Candidates: outer-surface samples the sharp-edge filter keeps (``clear``, N bool).
        self.smooth = obj.samples.outer if clear is None else clear & obj.samples.outer
        self.radius_of = [f.tip_radius for f in hand.fingers]
        self.trees = {r: obj.tree(r) for r in set(self.radius_of)}
        # Ball about ``centre`` (root frame; the frames' grasp centre) holding every
        # finger's reach in any orientation: frames that share a position (the frame
        # grid's consecutive orientations) share one tree query.
        reach = np.vstack([w.reach.points for w in workspaces])
        self.centre = np.zeros(3) if centre is None else np.asarray(centre, dtype=float)
        self.reach_radius = float(np.max(np.linalg.norm(reach - self.centre, axis=1)))
        self.reach_radius += max(w.reach.voxel for w in workspaces)
        self._near_at: tuple[np.ndarray, dict[float, tuple]] | None = None
        # One lookup per frame drops the near samples no finger reaches (reach model).
        # Grown to hold the reach ball (CoveringGrid), and each finger's map to hold the
        # union's box: the look-ups need no clamping.
        self._union: ReachUnion | None = None
        self._seeds: list[FingerSeeds] | None = None
        if model == 'reach':
            grid, origin, voxel = reach_union([w.reach for w in workspaces])
            union = CoveringGrid(grid, origin, voxel, self.centre - self.reach_radius,
                                 self.centre + self.reach_radius, False)
            self._union = ReachUnion(union.values.astype(np.uint8), union.origin, union.voxel,
                                     *union.strides)
            top = origin + np.array(grid.shape) * voxel
            grids = [CoveringGrid(w.reach.grid, w.reach.origin, w.reach.voxel, origin, top, -1)
                     for w in workspaces]
            # The look-up and the pre-screen of eligible, compiled (candidates.cpp).
            self._seeds = [FingerSeeds(g.values.astype(np.int32), g.origin, g.voxel,
                                       *g.strides, w.reach.axes)
                           for g, w in zip(grids, workspaces)]
        else:  # the sphere model: force axes per seed, a zero row for seed -1 (no voxel)
            self._axes = [np.vstack([w.reach.axes, np.zeros(3)]) for w in workspaces]

    def near_batch(self, rots: np.ndarray, trans: np.ndarray) -> dict[float, Near]:
        """Smooth samples the hand may reach in frames at one position, per tip radius.

        ``rots`` (M,3,3) and ``trans`` (M,3): the frames' palm poses, all with the grasp
        centre at the same point. Each entry is a Near: the paper's tree query, once for
        all fingers of that radius and all the frames (and reused by the next batch at
        the same position), the samples moved to each frame's hand frame and, in the
        reach model, those no finger reaches dropped; in frame order (candidates.cpp).
        """
        point = rots[0] @ self.centre + trans[0]
        last = self._near_at
        if last is None or float((point - last[0]) @ (point - last[0])) > 1e-18:
            found = {}
            for r, tree in self.trees.items():
                near = np.asarray(tree.query_ball_point(point, self.reach_radius), dtype=np.intp)
                near = near[self.smooth[near]]
                found[r] = (near, tree.data[near], self.obj.samples.normals[near])
            self._near_at = (point, found)
        out = {}
        rows = np.ascontiguousarray(rots.reshape(len(rots), 9))
        for r, (near, centres, normals) in self._near_at[1].items():
            entry, local, inverted, frame = near_in_frames(centres, normals, rows, trans,
                                                           self._union)
            # eigenpy answers a one-row matrix as a vector: back to rows of three.
            out[r] = (near[entry], local.reshape(-1, 3), inverted.reshape(-1, 3), frame)
        return out

    def frame_pools(self, poses: list[np.ndarray]) -> FramePools:
        """Every finger's candidate contacts for frames at one position (palm ``poses``)."""
        poses = np.asarray(poses)
        near = self.near_batch(poses[:, :3, :3], poses[:, :3, 3])
        pools, frame_of = [], []
        for fi in range(len(self.hand.fingers)):
            entry = near[self.radius_of[fi]]
            keep, pool = self.eligible(fi, entry)
            pools.append(pool)
            frame_of.append(entry[3][keep])
        return FramePools(pools, frame_of, len(poses))

    def eligible(self, finger: int, near: Near) -> tuple[np.ndarray, Pool]:
        """Return the entries of ``near`` the finger may contact, and their Pool (module doc).

        ``near``: a near_batch entry for the finger's tip radius. Independent of the
        other fingers, so a frame is dropped before any IK when fewer than three
        fingers have candidates.
        """
        ws = self.ws[finger]
        idx, local, inverted, _ = near
        sphere = None
        if self._seeds is not None:  # the reach model
            keep, seed, cos = self._seeds[finger].eligible(local, inverted, self.min_cos)
        else:
            seed = ws.reach.lookup(local)
            sphere = ws.sphere_of(local)
            usable = sphere >= 0
            hole = np.flatnonzero(usable & (seed < 0))
            if len(hole):
                seed[hole] = ws.reach.nearest(local[hole])
            # Every entry at once: a seed of -1 (no voxel) reads the zero row at the end.
            cos = np.einsum('ij,ij->i', self._axes[finger][seed], inverted)
            keep = np.flatnonzero((cos >= self.min_cos) & usable)
            cos, seed, sphere = cos[keep], seed[keep], sphere[keep]
        if self.hand.fingers[finger].low_dof:
            # Only where the tip sphere passes near the sample (the seed is the map's
            # sample nearest the voxel: within a voxel and a half of the curve's point).
            r = self.radius_of[finger]
            gap = np.linalg.norm(ws.reach.points[seed] - local[keep]
                                 - r * inverted[keep], axis=1) - r
            near_enough = np.abs(gap) < 1.5 * ws.reach.voxel
            keep, cos, seed = keep[near_enough], cos[near_enough], seed[near_enough]
            sphere = None if sphere is None else sphere[near_enough]
        return keep, Pool(idx[keep], local[keep], seed, inverted[keep], cos, sphere)
