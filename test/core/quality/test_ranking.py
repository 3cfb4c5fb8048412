"""Ranking: the key realises the paper's rule where it is well defined."""
import itertools

import numpy as np
import pytest

from grasp_planner_ros.core.quality.ranking import lift_first, paper_prefers, quality, sort_key


def test_quality_is_worst_of_best_three():
    assert quality([0.9, 0.2, 0.5, 0.7]) == 0.5
    assert quality([0.3, 0.6, 0.9]) == 0.3


def test_key_agrees_with_paper_when_one_grasp_has_three_contacts():
    rng = np.random.default_rng(0)
    grasps = [list(rng.random(n)) for n in rng.integers(3, 5, 200)]
    for a, b in itertools.permutations(grasps, 2):
        if 3 in (len(a), len(b)) and paper_prefers(a, b):
            assert sort_key(a, 0)[0] < sort_key(b, 1)[0]


def test_paper_rule_is_not_transitive_so_a_key_is_needed():
    g1, g2, g3 = [0.5, 0.95, 0.95], [0.2, 0.3, 0.99, 0.99], [0.1, 0.9, 0.99, 0.99]
    assert paper_prefers(g1, g2) and paper_prefers(g2, g3) and paper_prefers(g3, g1)


def test_sort_is_total_and_deterministic():
    grasps = [([0.5, 0.6, 0.7], 3), ([0.5, 0.6, 0.7], 1), ([0.4, 0.6, 0.7, 0.8], 2)]
    order = sorted(grasps, key=lambda g: sort_key(*g))
    assert [g[1] for g in order] == [2, 1, 3]


def test_robust_quality_weights_by_the_force_needed():
    from grasp_planner_ros.core.quality.ranking import ROBUST_FORCE, robust_quality
    scores = [0.9, 0.8, 0.7, 0.2]
    assert robust_quality(scores, ROBUST_FORCE / 2) == quality(scores)  # no bonus
    assert robust_quality(scores, 4 * ROBUST_FORCE) == pytest.approx(quality(scores) / 4)
    assert robust_quality(scores, float('inf')) == 0.0


def test_lift_first_orders_the_head_by_lift_and_keeps_the_rest():
    ordered = ['a', 'b', 'c', 'd', 'e']
    assert lift_first(ordered, [0.2, 0.9, 0.2]) == ['b', 'a', 'c', 'd', 'e']
    assert lift_first(ordered, []) == ordered
