"""Sharp edges of meshes and the exact, memory-bounded distance of points to them."""
import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.base.errors import PlanningStopped
from grasp_planner_ros.core.objects.sharp_edges import distance_to_segments, sharp_edges


def test_cube_has_twelve_sharp_edges():
    mesh = trimesh.creation.box((0.1, 0.1, 0.1))
    edges = sharp_edges(mesh, 80.0)
    lengths = np.linalg.norm(edges[:, 1] - edges[:, 0], axis=1)
    assert np.isclose(lengths.sum(), 12 * 0.1)


def test_sharp_edge_distance_is_exact_within_its_reach():
    rng = np.random.default_rng(3)
    segments = rng.uniform(-0.05, 0.05, (300, 2, 3))
    points = rng.uniform(-0.06, 0.06, (2000, 3))
    a, d = segments[:, 0], segments[:, 1] - segments[:, 0]
    p = points[:, None, :] - a[None]  # brute force, independent of the blocks and the tree
    t = np.clip(np.einsum('nej,ej->ne', p, d) / np.einsum('ej,ej->e', d, d), 0, 1)
    exact = np.linalg.norm(p - t[..., None] * d[None], axis=2).min(axis=1)
    everywhere = distance_to_segments(points, segments)
    assert np.allclose(everywhere, exact, atol=1e-12)
    reach = 0.004
    near = distance_to_segments(points, segments, reach)
    inside = exact <= reach
    assert inside.sum() > 100 and np.allclose(near[inside], exact[inside], atol=1e-12)
    assert np.all(np.isinf(near[~inside]))


def test_sharp_edge_distance_memory_is_bounded_and_it_can_be_stopped():
    """50 000 sharp edges within memory: no (points, E, 3) temporaries (600 MB once)."""
    import tracemalloc

    rng = np.random.default_rng(4)
    starts = rng.uniform(-0.05, 0.05, (50_000, 3))
    segments = np.stack([starts, starts + rng.normal(0, 0.002, (50_000, 3))], axis=1)
    points = rng.uniform(-0.05, 0.05, (20_000, 3))
    tracemalloc.start()
    try:
        distance_to_segments(points, segments, reach=0.01)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 200e6, f'{peak / 1e6:.0f} MB'
    calls = []
    with pytest.raises(PlanningStopped):
        distance_to_segments(points, segments, 0.01, lambda: calls.append(1) or len(calls) > 3)
    assert len(calls) == 4  # polled between blocks, stopped at the first True
