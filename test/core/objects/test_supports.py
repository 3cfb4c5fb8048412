"""Resting poses on a table: which face, where the plane is, bad counts named."""
import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.objects.supports import (SAME_PLANE_DEG, centre_of_mass,
                                                     stable_supports)

from ...conftest import SHARED_OBJECTS


def test_a_flat_box_rests_on_its_large_faces_first():
    box = trimesh.creation.box((0.10, 0.06, 0.02))
    box.apply_translation((0.01, 0.02, 0.03))
    supports = stable_supports(box, 6)
    assert len(supports) == 6
    probabilities = [s.probability for s in supports]
    assert probabilities == sorted(probabilities, reverse=True)
    assert sum(probabilities) == pytest.approx(1.0, abs=1e-6)
    for s in supports[:2]:  # the two 10 x 6 cm faces, each about 3 times the 10 x 2 cm
        assert abs(s.up[2]) == pytest.approx(1.0)
        # the table touches the lowest face: its height is the box's extent along up
        assert s.height == pytest.approx(min(box.vertices @ s.up))
        assert s.heights(box.vertices).min() == pytest.approx(0.0, abs=1e-12)
    assert {round(float(s.up[2])) for s in supports[:2]} == {-1, 1}
    assert supports[2].probability < supports[1].probability


def test_count_bounds_and_none():
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    assert stable_supports(box, 0) == []
    assert len(stable_supports(box, 20)) == 6  # a cube has six
    for bad in (-1, 21, 2.5, True):
        with pytest.raises(PlannerInputError, match='supports'):
            stable_supports(box, bad)


def test_an_open_mesh_rests_by_its_hull():
    """The open bottle (no volume of its own) rests as its convex hull does."""
    bottle = trimesh.load(SHARED_OBJECTS / 'bottle.off', force='mesh')
    bottle.apply_scale(0.001)
    assert not bottle.is_watertight
    np.testing.assert_allclose(centre_of_mass(bottle), bottle.convex_hull.center_mass)
    first = stable_supports(bottle, 1)[0]
    assert abs(first.up[2]) > 0.99  # on one of its two flat sides (27 mm thick along z)
    assert np.ptp(first.heights(bottle.vertices)) == pytest.approx(bottle.extents[2], rel=0.05)


def test_near_planes_of_a_rounded_mesh_are_one_pose():
    """A smooth flat ellipsoid rests on its two broad sides, each many small hull faces
    that trimesh gives a pose of their own: two poses, each its faces' summed chance."""
    lentil = trimesh.creation.icosphere(subdivisions=4)
    lentil.apply_scale((0.05, 0.03, 0.015))
    transforms, probabilities = trimesh.poses.compute_stable_poses(lentil, n_samples=1,
                                                                   sigma=0.0)
    assert len(transforms) > 2
    supports = stable_supports(lentil, 20)
    assert len(supports) == 2
    assert sorted(round(float(s.up[2])) for s in supports) == [-1, 1]
    raw = np.array([np.asarray(t)[2, :3] for t in transforms])
    for s in supports:
        same = np.degrees(np.arccos(np.clip(raw @ s.up, -1, 1))) < SAME_PLANE_DEG
        assert s.probability == pytest.approx(probabilities[same].sum())
    assert sum(s.probability for s in supports) == pytest.approx(1.0, abs=1e-6)


def test_a_known_table_is_the_one_support():
    from grasp_planner_ros.core.objects.supports import plane_support
    from grasp_planner_ros.core.search.params import PlannerParams
    support = plane_support((0.0, 0.0, 2.0, -0.1))  # z = 0.05, normal up, unscaled
    assert np.allclose(support.up, [0.0, 0.0, 1.0]) and support.height == pytest.approx(0.05)
    assert support.probability == 1.0
    assert support.heights(np.array([[0.0, 0.0, 0.08]]))[0] == pytest.approx(0.03)
    PlannerParams(table=(0.0, 0.0, 1.0, 0.0)).validate()
    for bad in (PlannerParams(table=(0.0, 0.0, 1.0, 0.0), supports=2),
                PlannerParams(table=(0.0, 0.0, 0.0, 1.0)), PlannerParams(table=(1.0, 2.0))):
        with pytest.raises(PlannerInputError, match='table'):
            bad.validate()
