"""The solid of an object seen from one view: closed, around the true object, errors named."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.objects import cloud_solid, cloud_surface
from grasp_planner_ros.core.objects.model import facing

from .cloud_views import standing_cylinder, view_cloud, view_from

TABLE = (0.0, 0.0, 1.0, 0.0)


@pytest.fixture(scope='module')
def can_view():
    """A can on the table seen from 0.6 m, 45 degrees down, and the true can."""
    can = standing_cylinder()
    eye = view_from(45.0, -80.0, 0.6, [0.0, 0.0, 0.06])
    return can, eye, view_cloud(can, eye)


def inside_share(solid: trimesh.Trimesh, mesh: trimesh.Trimesh, count: int = 2000) -> float:
    """Share of points drawn inside ``mesh`` that ``solid`` contains."""
    return float(np.mean(solid.contains(trimesh.sample.volume_mesh(mesh, count))))


@pytest.mark.parametrize('completion', ['none', 'mirror'])
def test_the_solid_is_closed_and_holds_the_true_object(can_view, completion):
    can, eye, cloud = can_view
    solid = cloud_solid.object_solid(cloud, eye, TABLE, completion=completion)
    assert solid.is_watertight and solid.volume > 0
    # The hidden volume is where the object may be: most of the true can is inside.
    assert inside_share(solid, can) > 0.85
    if completion == 'mirror':  # the guessed back is close: not much more than the can
        assert solid.volume < 1.25 * can.volume
        assert inside_share(can, solid) > 0.85
    else:  # the shadow reaches behind the can: more volume than it
        assert solid.volume > can.volume


def test_seen_faces_lie_on_the_true_surface_and_face_the_camera(can_view):
    can, eye, cloud = can_view
    solid = cloud_solid.object_solid(cloud, eye, TABLE, completion='none')
    seen = facing(solid, eye)
    assert seen.sum() > 100
    _, gap, _ = trimesh.proximity.closest_point(can, solid.triangles_center[seen])
    assert np.percentile(gap, 95) < 0.003
    # The rest (walls along the rays, the back) does not face the camera.
    towards = eye - solid.triangles_center[~seen]
    cos = np.einsum('ij,ij->i', solid.face_normals[~seen], towards) / np.linalg.norm(
        towards, axis=1)
    assert np.all(cos < np.cos(np.radians(85.0)) + 1e-9)


def test_the_mirror_plane_of_a_can_holds_its_axis(can_view):
    _, eye, cloud = can_view
    plane = cloud_surface.unit_plane(TABLE)
    points, _ = cloud_surface.smoothed(cloud_surface.clean_cloud(cloud, plane), eye)
    normal, offset = cloud_solid.mirror_plane(points, eye, plane)
    assert abs(normal[2]) < 1e-9  # square to the table
    assert abs(offset) < 0.006  # through the can's axis (x = y = 0)


@pytest.mark.parametrize('bearing', [-60.0, -20.0])
def test_the_mirrored_back_ends_where_the_mirrored_surface_does(bearing):
    # A flat bottle-sized box seen across its faces: the two shadows' walls along the rays
    # cross beyond its silhouette in wedges 17 to 47 mm long that neither view carves;
    # the convex hull of the seen and mirrored points cuts them off.
    box = trimesh.creation.box([0.05, 0.027, 0.085])
    box.apply_translation([0.0, 0.0, 0.0425])
    eye = view_from(45.0, bearing, 0.6, [0.0, 0.0, 0.04])
    solid = cloud_solid.object_solid(view_cloud(box, eye), eye, TABLE, completion='mirror')
    outside = -trimesh.proximity.signed_distance(box, solid.vertices)
    assert outside.max() < 0.008
    assert solid.volume < 1.1 * box.volume
    assert inside_share(solid, box) > 0.85


def test_cleaning_drops_the_table_and_outliers(can_view):
    _, _, cloud = can_view
    rng = np.random.default_rng(3)
    table = np.column_stack([rng.uniform(-0.1, 0.1, (300, 2)), rng.normal(0, 0.001, 300)])
    stray = np.array([[0.3, 0.3, 0.2], [-0.25, 0.2, 0.3], [0.2, -0.3, 0.25]])
    kept = cloud_surface.clean_cloud(np.vstack([cloud, table, stray]),
                                     cloud_surface.unit_plane(TABLE))
    assert np.all(kept[:, 2] > cloud_surface.SUPPORT_MARGIN)
    assert np.min(np.linalg.norm(kept[:, None] - stray[None], axis=2)) > 0.05
    assert len(kept) > 0.2 * len(cloud)


def test_smoothing_keeps_the_border_in_place():
    grid = np.stack(np.meshgrid(np.arange(6.0), np.arange(6.0)), axis=-1).reshape(-1, 2)
    points = np.column_stack([grid * 0.01, np.random.default_rng(0).normal(0, 1e-3, 36)])
    triangles = _grid_triangles(6)
    out = cloud_surface.taubin(points, triangles)
    border = np.unique(cloud_surface.border_edges(triangles))
    assert np.allclose(out[border], points[border])
    inner = np.setdiff1d(np.arange(36), border)
    assert np.std(out[inner, 2]) < np.std(points[inner, 2])


def _grid_triangles(n: int) -> np.ndarray:
    quads = [(r * n + c, r * n + c + 1, (r + 1) * n + c + 1, (r + 1) * n + c)
             for r in range(n - 1) for c in range(n - 1)]
    return np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])


@pytest.mark.parametrize('case,name', [
    ('few', 'object cloud'), ('nan', 'object cloud'), ('no_view', 'viewpoint'),
    ('view_inside', 'viewpoint'), ('too_many', 'object cloud'), ('flat', 'object cloud'),
    ('bad_support', 'support'), ('completion', 'completion')])
def test_bad_clouds_are_refused_by_name(can_view, case, name):
    _, eye, cloud = can_view
    kwargs = {'points': cloud, 'viewpoint': eye, 'support': TABLE}
    if case == 'few':
        kwargs['points'] = cloud[:60]
    elif case == 'nan':
        kwargs['points'] = np.vstack([cloud, [[np.nan, 0.0, 0.0]]])
    elif case == 'no_view':
        kwargs['viewpoint'] = None
    elif case == 'view_inside':
        kwargs['viewpoint'] = cloud[10]
    elif case == 'too_many':
        kwargs['max_points'] = 500
    elif case == 'flat':  # a sheet floating in front of the camera: one normal
        grid = np.stack(np.meshgrid(np.linspace(0, 0.1, 40), np.linspace(0, 0.1, 40)), -1)
        kwargs.update(points=np.column_stack([grid.reshape(-1, 2), np.full(1600, 0.1)]),
                      viewpoint=(0.05, 0.05, 0.7), support=None)
    elif case == 'bad_support':
        kwargs['support'] = (0.0, 0.0, 0.0, 1.0)
    else:
        kwargs['completion'] = 'guess'
    with pytest.raises(PlannerInputError) as err:
        cloud_solid.object_solid(**kwargs)
    assert err.value.subject == name
