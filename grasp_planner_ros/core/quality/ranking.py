"""Grasp ranking (paper 3.6.3) by the curvature comparator, as a well-defined sort.

The paper compares g1 (n1 contacts) with g2 (n2 >= n1): the smallest curvature
score of g1 against the (n2 - n1 + 1)-th smallest of g2; bigger is better. Read
literally this relation is not transitive (g1 = [0.5], g2 = [0.2, 0.3],
g3 = [0.1, 0.9] with three-contact g1 written by its minimum: g1 > g2 (0.5 > 0.3),
g2 > g3 (0.2 > 0.1), g3 > g1 (0.9 > 0.5)), so it cannot drive a sort. We realise
it with a key: a grasp's quality is its (n - 2)-th smallest score, the worst score
among its best three contacts (three is the least a force-closure grasp needs).
This is exactly the paper's rule whenever one of the two grasps has three
contacts. Ties: higher minimum score, then more contacts, then lower frame index.

The robust ranking (the default) weights that quality by how little force the
grasp needs: ``quality * min(1, ROBUST_FORCE / peak)``, with ``peak`` the smallest
peak normal contact force (N) that resists a 1 N load at the object's centre in each
of +-x, +-y, +-z (stability.peak_contact_force). Grasps that need at most
ROBUST_FORCE newtons per newton of load keep the paper's order; weaker ones fall in
proportion. Measured in MuJoCo (benchmarks/bench_physics.py, best 30 holding): Allegro
on the horse 21 -> 30, on the teapot 8 -> 24; the SAH on the mug 21 -> 19.

A list planned for the one table its object is known to stand on (a cloud's,
``PlannerParams.table``) then takes its best LIFT_TOP grasps in the order of their lift
capacity off that table (stability.lift_capacity: how much of their contacts' force
carries the weight up with no torque about the centre of mass), the rest as ranked: the
first grasp is the one of the best that carries the weight best. On one-view lists
(benchmarks/bench_cloud.py, development views), the first try's picks SAH 40 -> 47 and
Allegro 46 -> 49 of 60 (a flat bottle no longer turns in the hand as it rises).
"""
from __future__ import annotations

from collections.abc import Sequence


def quality(scores: Sequence[float]) -> float:
    """Worst curvature score among the best three contacts (scores in [0, 1])."""
    ordered = sorted(scores)
    return float(ordered[len(ordered) - 3]) if len(ordered) >= 3 else float(ordered[0])


ROBUST_FORCE = 2.0  # N of peak contact force per N of load that costs nothing
LIFT_TOP = 12       # grasps of a table's list ordered by lift capacity


def robust_quality(scores: Sequence[float], peak_force: float) -> float:
    """Curvature quality weighted by the force a grasp needs (module doc)."""
    return quality(scores) * min(1.0, ROBUST_FORCE / peak_force)


def sort_key(scores: Sequence[float], frame: int, value: float | None = None
             ) -> tuple[float, float, int, int]:
    """Key whose ascending order is best grasp first.

    ``value``: the grasp's ranking quality (robust_quality); the paper's quality if None.
    """
    return (-(quality(scores) if value is None else value), -min(scores), -len(scores), frame)


def paper_prefers(scores_a: Sequence[float], scores_b: Sequence[float]) -> bool:
    """Apply the paper's pairwise rule: whether grasp a is strictly better than b."""
    small, big = (scores_a, scores_b) if len(scores_a) <= len(scores_b) else (scores_b, scores_a)
    k = len(big) - len(small)
    sc_small, sc_big = min(small), sorted(big)[k]
    return sc_small > sc_big if small is scores_a else sc_big > sc_small


def lift_first(ordered: list, lifts: Sequence[float]) -> list:
    """Return ``ordered`` with its first len(lifts) items by ``lifts``, largest first.

    ``lifts``: the lift capacities of ``ordered[:len(lifts)]``; ties keep their order.
    """
    head = sorted(range(len(lifts)), key=lambda i: -lifts[i])
    return [ordered[i] for i in head] + list(ordered[len(lifts):])
