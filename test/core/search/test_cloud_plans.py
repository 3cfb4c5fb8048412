"""Lists planned from one depth view: contacts on the true object, seen side only, cached."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy import optimize

from grasp_planner_ros.core.objects.model import FACING_COS, ObjectModel, load_mesh
from grasp_planner_ros.core.quality import ranking
from grasp_planner_ros.core.search.cloud_plans import (cloud_params, cloud_solid_file,
                                                       plan_from_cloud)
from grasp_planner_ros.core.search.params import PlannerParams

from ...grasp_checker import GraspChecker
from ..objects.cloud_views import standing_cylinder, view_cloud, view_from

TABLE = (0.0, 0.0, 1.0, 0.0)
FRAMES = PlannerParams(positions=30, orientations=30)


@pytest.fixture(scope='module')
def can_view():
    """A can on the table seen from 0.7 m, 40 degrees down; the true can; the cloud."""
    can = standing_cylinder()
    eye = view_from(40.0, 30.0, 0.7, [0.0, 0.0, 0.06])
    return can, eye, view_cloud(can, eye, seed=2)


def test_contacts_lie_on_the_true_object(can_view, tmp_path, shared_cache):
    can, eye, cloud = can_view
    result = plan_from_cloud('sah_right', cloud, eye, FRAMES, solids_dir=tmp_path,
                             support=TABLE, completion='mirror', cache_dir=shared_cache)
    assert len(result.grasps) >= 3, result.stats['stages']
    contacts = np.array([c.position for g in result.grasps for c in g.contacts])
    normals = np.array([c.normal for g in result.grasps for c in g.contacts])
    _, gap, _ = trimesh.proximity.closest_point(can, contacts)
    assert np.percentile(gap, 95) < 0.004 and gap.max() < 0.008
    # The mirrored back holds contacts too: the can is gripped around.
    assert np.any(np.einsum('ij,ij->i', normals, eye - contacts) < 0)
    # The planner's own geometry on its solid, checked independently (no penetration,
    # contacts on the links that name them, force closure).
    checker = GraspChecker(result, load_mesh(result.object['mesh']))
    problems = {g.rank: checker.problems(g) for g in result.grasps[:15]}
    assert {k: v for k, v in problems.items() if v} == {}
    # Its support is the table it was seen on (not a resting pose of the solid), and the
    # grasps the planner found with that table as an obstacle clear it (the checker's
    # kinematics: 3 mm less the 1 mm the collider shrinks fingertips by).
    [table] = result.stats['supports']
    assert np.allclose(table['up'], [0.0, 0.0, 1.0]) and abs(table['height']) < 1e-9
    stages = result.stats['stages']
    found = stages.get('support_grasps', 0) + stages.get('support_frame_grasps', 0)
    clear = [g for g in result.grasps if checker.lowest(g, table['up']) >= 0.002 - 1e-6]
    assert found > 0 and len(clear) >= found
    # Its best grasps come in the order of their lift capacity off that table (an LP of
    # scipy's own here: the largest upward force with no torque, normal forces <= 1 N).
    solid = load_mesh(result.object['mesh'])
    grid = len(result.grasps) - stages.get('support_frame_grasps', 0)
    lifts = [upward_capacity(g, solid.center_mass, result.friction_coefficient)
             for g in result.grasps[:min(ranking.LIFT_TOP, grid)]]
    assert len(lifts) >= 5 and np.all(np.diff(lifts) <= 1e-6), lifts


def upward_capacity(grasp, centre: np.ndarray, mu: float, edges: int = 8) -> float:
    """Return the largest force along +z the contacts' cones give with no torque (N)."""
    columns, rows = [], []
    for k, c in enumerate(grasp.contacts):
        inward = -np.asarray(c.normal) / np.linalg.norm(c.normal)
        a = np.cross(inward, [1.0, 0.0, 0.0] if abs(inward[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        b = np.cross(inward, a)
        for t in 2.0 * np.pi * np.arange(edges) / edges:
            f = inward + mu * (np.cos(t) * a + np.sin(t) * b)
            f /= np.linalg.norm(f)
            columns.append(np.r_[f, np.cross(np.asarray(c.position) - centre, f)])
            rows.append(k)
    w = np.array(columns).T
    n = w.shape[1]
    equal = np.hstack([w, -np.array([[0.0], [0.0], [1.0], [0.0], [0.0], [0.0]])])
    bound = np.zeros((len(grasp.contacts), n + 1))
    bound[rows, np.arange(n)] = 1.0 / np.sqrt(1.0 + mu * mu)
    res = optimize.linprog(np.r_[np.zeros(n), -1.0], A_ub=bound,
                           b_ub=np.ones(len(grasp.contacts)), A_eq=equal, b_eq=np.zeros(6))
    return float(-res.fun) if res.status == 0 else 0.0


def test_without_completion_only_the_seen_surface_takes_contacts(can_view, tmp_path):
    _, eye, cloud = can_view
    solid = load_mesh(cloud_solid_file(cloud, eye, tmp_path, TABLE))
    obj = ObjectModel(solid, 'seen', None, 1.0, 0.004, 80.0, visible_from=tuple(eye))
    s = obj.samples
    assert 100 < s.outer.sum() < 0.5 * len(s.outer)  # the walls and the back take none
    towards = eye - s.points[s.outer]
    towards /= np.linalg.norm(towards, axis=1, keepdims=True)
    assert np.all(np.einsum('ij,ij->i', s.normals[s.outer], towards) >= FACING_COS - 1e-9)
    # Each candidate lies on the camera's points (the seen surface, not a guess).
    near = np.min(np.linalg.norm(s.points[s.outer][:, None] - cloud[None, ::2], axis=2), axis=1)
    assert np.percentile(near, 99) < 0.005


def test_a_cloud_is_one_object_and_one_list(can_view, tmp_path, shared_cache):
    _, eye, cloud = can_view
    first = cloud_solid_file(cloud, eye, tmp_path, TABLE)
    assert first.name.startswith('cloud_') and len(first.stem) == len('cloud_') + 16
    assert cloud_solid_file(cloud, eye, tmp_path, TABLE) == first
    moved = cloud_solid_file(cloud, eye + [0.0, 0.0, 0.01], tmp_path, TABLE)
    assert moved != first and len(list(tmp_path.glob('cloud_*.ply'))) == 2
    assert not list(tmp_path.glob('.*tmp'))  # written atomically, nothing left behind
    params = PlannerParams(positions=10, orientations=10)
    lists = tmp_path / 'lists'
    planned = plan_from_cloud('sah_right', cloud, eye, params, solids_dir=tmp_path,
                              support=TABLE, completion='none', cache_dir=lists)
    again = plan_from_cloud('sah_right', cloud, eye, params, solids_dir=tmp_path,
                            support=TABLE, completion='none', cache_dir=lists)
    assert planned.stats['cached'] is False and again.stats['cached'] is True
    assert again.object['name'] == first.stem and again.grasps == planned.grasps
    assert planned.stats['object']['seen_samples'] < planned.stats['object']['samples']


def test_picks_and_a_press_need_the_cloud_s_table():
    """A node's pick checks and fingertips' press apply to a cloud seen on a table only."""
    node = PlannerParams(pick_checks=2, supports=8, table_press=0.01)
    bare = cloud_params(node, (0.0, 0.0, 1.0), None, 'mirror')
    assert (bare.pick_checks, bare.table_press, bare.table, bare.supports) == (0, 0.0, None, 0)
    bare.validate()
    seen = cloud_params(node, (0.0, 0.0, 1.0), (0.0, 0.0, 1.0, 0.0), 'mirror')
    assert (seen.pick_checks, seen.table_press, seen.supports) == (2, 0.01, 0)
    assert seen.table == (0.0, 0.0, 1.0, 0.0)
    seen.validate()
