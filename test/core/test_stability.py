"""Force closure LP on grasps whose answer is known."""
import numpy as np

from grasp_planner_ros.core.stability import (force_closure_margin, is_force_closure,
                                              primitive_wrenches)

C = np.zeros(3)


def test_three_contacts_on_a_sphere_equator():
    a = np.radians([0, 120, 240])
    p = np.stack([np.cos(a), np.sin(a), 0 * a], 1)
    assert is_force_closure(p, p, 0.5, C, 1.0)


def test_antipodal_pair_cannot_resist_torsion():
    p = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    assert not is_force_closure(p, p, 0.5, C, 1.0)


def test_contacts_on_one_side_are_not_closure():
    a = np.radians([0, 30, 60])
    p = np.stack([np.cos(a), np.sin(a), 0 * a], 1)
    assert not is_force_closure(p, p, 0.5, C, 1.0)


def test_friction_matters_for_a_pinch():
    p = np.array([[0.03, 0.02, 0], [0.03, -0.02, 0], [-0.03, 0, 0.0]])
    n = np.array([[1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0]])
    assert is_force_closure(p, n, 0.5, C, 0.05)
    assert not is_force_closure(p, n, 0.0, C, 0.05)
    assert force_closure_margin(primitive_wrenches(p, n, 0.1, C, 0.05)) > 1e-4


def test_wrench_shape_and_rank_deficiency():
    p = np.array([[0.0, 0, 1.0]])
    w = primitive_wrenches(p, p, 0.5, C, 1.0, edges=6)
    assert w.shape == (6, 6)
    assert force_closure_margin(w) == 0.0
