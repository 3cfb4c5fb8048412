"""Mean curvature against analytic values, and the curvature score of samples."""
import numpy as np
import trimesh

from grasp_planner_ros.core.objects.curvature import vertex_mean_curvature
from grasp_planner_ros.core.objects.model import load_object


def test_sphere_curvature_is_one_over_radius():
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=0.05)
    h = vertex_mean_curvature(mesh)
    np.testing.assert_allclose(h, 20.0, rtol=0.02)


def test_curvature_score_prefers_flat_regions(tmp_path):
    """Against the analytic mean curvature: 1/(2r) on the cylinder, 1/r on the caps."""
    r = 0.02
    mesh = trimesh.creation.capsule(height=0.1, radius=r, count=[48, 48])
    z = np.abs(mesh.vertices[:, 2])
    h = np.abs(vertex_mean_curvature(mesh))
    assert abs(np.median(h[z < 0.0505]) - 1 / (2 * r)) < 0.15 / (2 * r)  # the seam rings
    assert abs(np.median(h[z > 0.055]) - 1 / r) < 0.15 / r
    mesh.export(tmp_path / 'capsule.stl')
    obj = load_object(tmp_path / 'capsule.stl', sample_step=0.003)
    s = obj.samples
    cyl = np.abs(s.points[:, 2]) < 0.03
    cap = np.abs(s.points[:, 2]) > 0.06
    assert s.curvature_score[cyl].mean() > s.curvature_score[cap].mean()
