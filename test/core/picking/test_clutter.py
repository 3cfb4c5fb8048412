"""Picks among neighbours: layouts at the asked gaps, settling together, the variants.

The gaps are measured with trimesh's own surface distances, not the layout's samples;
whether a neighbour moved is read from MuJoCo's bodies after each execution.
"""
import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.physics.convex import convex_parts
from grasp_planner_ros.core.picking.clutter import (VARIANTS, lay_out, resting_poses,
                                                    run_scene, summary)
from grasp_planner_ros.core.picking.execution import MAX_NEIGHBOUR_SHIFT
from grasp_planner_ros.core.picking.scene import Neighbour, build_scene
from grasp_planner_ros.core.selection.environment import Environment, Obstacle

from ...conftest import SHIPPED_OBJECTS
from .conftest import TABLE


def placed_mesh(mesh, pose):
    out = mesh.copy()
    out.apply_transform(pose)
    return out


def test_layouts_keep_the_asked_gaps_and_stand_on_the_table():
    box, can = load_mesh(SHIPPED_OBJECTS / 'box.stl'), load_mesh(SHIPPED_OBJECTS / 'can.stl')
    rng = np.random.default_rng(4)
    for _ in range(3):
        placed = lay_out(rng, box, [can, box, can], np.array([0.0, 0.0]), (0.005, 0.04))
        assert len(placed) >= 3
        target = placed_mesh(box, placed[0].pose)
        assert target.bounds[0, 2] == pytest.approx(0.0, abs=1e-9)
        assert target.centroid[:2] == pytest.approx([0.0, 0.0], abs=0.03)
        for p in placed[1:]:
            other = placed_mesh(p.mesh, p.pose)
            assert other.bounds[0, 2] == pytest.approx(0.0, abs=1e-9)
            samples, _ = trimesh.sample.sample_surface(other, 4000, seed=1)
            gap = np.min(np.abs(trimesh.proximity.signed_distance(target, samples)))
            assert 0.003 < gap < 0.042, gap  # the asked 5 to 40 mm, up to the sampling


def test_resting_poses_are_probable_ones():
    transforms, probabilities = resting_poses(load_mesh(SHIPPED_OBJECTS / 'can.stl'))
    assert probabilities.sum() == pytest.approx(1.0)
    assert len(transforms) in (2, 3)  # a can stands on either end or lies on its side


def test_a_scene_among_neighbours_runs_every_variant(sah_mug):
    box = load_mesh(SHIPPED_OBJECTS / 'box.stl')
    parts = convex_parts(box, sah_mug.cache)
    rng = np.random.default_rng(1)
    placed = lay_out(rng, sah_mug.mesh, [box, box], np.array([0.0, 0.0]), (0.01, 0.03))
    assert len(placed) == 3
    scene = build_scene(sah_mug.hand, sah_mug.parts, Environment([TABLE]),
                        cache_dir=sah_mug.cache,
                        neighbours=(Neighbour('box', parts), Neighbour('box', parts)))
    trial = run_scene(scene, sah_mug.selector, placed, ['mug', 'box', 'box'], rng)
    assert trial.settled
    assert all(r[2, 3] > -0.005 for r in trial.rests)  # on the table, not through it
    assert set(trial.outcomes) == set(VARIANTS)
    assert all(0.0 < g < 0.04 for g in trial.gaps)
    for variant, outcomes in trial.outcomes.items():
        for o in outcomes:
            assert o.success == (not o.failure)
            if o.success:
                assert o.neighbour_shift <= MAX_NEIGHBOUR_SHIFT
            if o.failure == 'neighbour':
                assert o.neighbour_shift > MAX_NEIGHBOUR_SHIFT
    # The neighbours stand in the hand's way: their meshes at rest remove grasps the bare
    # table allows, and every grasp they leave is one the table allows.
    meshes = Environment([TABLE] + [Obstacle('mesh', (), r, p.mesh)
                                    for p, r in zip(placed[1:], trial.rests[1:])])
    among = {s.rank for s in sah_mug.selector.select(trial.rests[0], meshes).grasps}
    bare = {s.rank for s in sah_mug.selector.select(trial.rests[0],
                                                    Environment([TABLE])).grasps}
    assert among and among < bare
    # Knowing the neighbours (exactly, or as the camera sees them) picks the mug; ignoring
    # them, the first grasp does not.
    assert trial.first_try('meshes') and trial.first_try('cloud'), trial.to_dict()
    assert not trial.first_try('none'), trial.to_dict()
    counts = summary([trial], 3)
    assert counts['meshes']['within_tries'] == 1
