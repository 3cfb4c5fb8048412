"""Candidates (Algorithm 2's queries): each workspace model's, best aligned first."""
import numpy as np

from ...conftest import PARAMS, frames_of


def test_candidates_lie_in_their_model_and_come_best_aligned_first(planners):
    checked = 0
    for model, planner in planners.items():
        finder = planner.search.finder
        for i, rot, trans in frames_of(planner):
            pools = finder.frame_pools([planner.frames.palm_pose(i)])
            for fi, finger in enumerate(planner.hand.fingers):
                ws = planner.workspaces[fi]
                pool = pools.pool(0, fi)
                # The compiled loop's order, the first max_candidates (what it tries).
                placer = planner.search._placers[fi]
                order = placer.order(pool.cos, pool.inverted, None, pool.sphere)
                assert sorted(order.tolist()) == list(range(len(pool.samples)))
                chosen = order[:PARAMS.max_candidates]
                samples, targets, seeds = (pool.samples[chosen], pool.targets[chosen],
                                           pool.seeds[chosen])
                assert len(samples) <= PARAMS.max_candidates
                if not len(samples):
                    continue
                checked += len(samples)
                smp = planner.obj.samples
                # Targets are the samples' fingertip centres, in the root frame.
                centres = smp.points[samples] + finger.tip_radius * smp.normals[samples]
                np.testing.assert_allclose(targets, (centres - trans) @ rot, atol=1e-12)
                if model == 'spheres':
                    d = np.linalg.norm(targets[:, None] - ws.centres[None], axis=2)
                    assert np.all((d <= ws.radii[None]).any(axis=1))
                else:
                    assert np.all(ws.reach.lookup(targets) == seeds)
                cos = np.einsum('ij,ij->i', ws.reach.axes[seeds],
                                -(smp.normals[samples] @ rot))
                assert np.all(cos >= finder.min_cos - 1e-12)
                assert np.all(np.diff(cos) <= 1e-12)
    assert checked > 1000
