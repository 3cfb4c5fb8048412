"""Off-screen pictures: PNGs of the requested size that show the hand, contacts, surface."""
import numpy as np
import pytest
from PIL import Image

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.objects.model import (load_mesh, normalised_curvature,
                                                  vertex_mean_curvature)
from grasp_planner_ros.core.pictures.render import (render_curvature, render_grasps,
                                                    render_workspaces)
from grasp_planner_ros.core.search.planner import PlannerParams, plan
from grasp_planner_ros.core.search.models.workspace import WorkspaceParams
from grasp_planner_ros.core.search.models.workspace_cache import load_workspaces

from ...conftest import SHIPPED_OBJECTS


def pixels(path, size):
    image = Image.open(path)
    image.load()
    assert image.format == 'PNG' and image.size == size
    return np.asarray(image.convert('RGB')).astype(int)


def share(rgb, test) -> float:
    """Fraction of pixels for which test(r, g, b) holds."""
    return float(np.mean(test(rgb[..., 0], rgb[..., 1], rgb[..., 2])))


@pytest.fixture(scope='module')
def mug():
    hand = load_hand('sah_right')
    path = SHIPPED_OBJECTS / 'mug.obj'
    return hand, plan(hand, path, 1.0, PlannerParams(positions=20, orientations=30)), \
        load_mesh(path)


def test_grasp_grid_shows_hand_object_and_contacts(mug, tmp_path):
    hand, grasps, mesh = mug
    out = tmp_path / 'grid.png'
    render_grasps(hand, grasps, mesh, [g.rank for g in grasps.grasps[:4]], out, (800, 600))
    rgb = pixels(out, (800, 600))
    assert share(rgb, lambda r, g, b: (b > r + 40) & (b > 120)) > 0.01   # blue hand
    assert share(rgb, lambda r, g, b: (abs(r - g) < 12) & (abs(g - b) < 12)
                 & (r < 235) & (r > 60)) > 0.01                          # grey object
    assert share(rgb, lambda r, g, b: (r > 180) & (g < 190) & (b < 90)) > 1e-4  # cones
    assert share(rgb, lambda r, g, b: (r > 250) & (g > 250) & (b > 250)) > 0.3  # background


def test_single_grasp_and_bad_inputs(mug, tmp_path):
    hand, grasps, mesh = mug
    render_grasps(hand, grasps, mesh, [0], tmp_path / 'one.png', (320, 240))
    assert pixels(tmp_path / 'one.png', (320, 240)).std() > 10
    with pytest.raises(ValueError, match='at least 64'):
        render_grasps(hand, grasps, mesh, [0], tmp_path / 'x.png', (10, 10))
    with pytest.raises(IndexError):
        render_grasps(hand, grasps, mesh, [99999], tmp_path / 'x.png', (320, 240))
    assert not (tmp_path / 'x.png').exists()


def test_curvature_and_workspace_figures(tmp_path):
    mesh = load_mesh(SHIPPED_OBJECTS / 'mug.obj')
    render_curvature(mesh, normalised_curvature(vertex_mean_curvature(mesh)),
                     tmp_path / 'curv.png', 'mug', (500, 400))
    rgb = pixels(tmp_path / 'curv.png', (500, 400))
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 100  # a colour map, not one tint
    hand = load_hand('tri_finger')
    render_workspaces(hand, load_workspaces(hand, WorkspaceParams(), tmp_path / 'c'),
                      tmp_path / 'ws.png', (500, 400))
    rgb = pixels(tmp_path / 'ws.png', (500, 400))
    assert share(rgb, lambda r, g, b: (r < 250) | (g < 250) | (b < 250)) > 0.05
