"""Grasp geometry: posed hand shapes touch the contacts, cones have the friction angle."""
import math

import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.pictures.scene import (export_glb, friction_cone, grasp_scene,
                                                   grasp_shapes)
from grasp_planner_ros.core.search.planner import PlannerParams, plan

from ...conftest import SHIPPED_OBJECTS


@pytest.fixture(scope='module')
def box_list():
    hand = load_hand('tri_finger')
    mesh_path = SHIPPED_OBJECTS / 'box.stl'
    grasps = plan(hand, mesh_path, 1.0, PlannerParams(positions=20, orientations=30))
    assert grasps.grasps
    return hand, grasps, load_mesh(mesh_path)


def test_fingertip_shapes_sit_on_the_contacts(box_list):
    hand, grasps, _ = box_list
    tips = {f.name: (f.tip_link, f.tip_radius) for f in hand.fingers}
    for g in grasps.grasps[:5]:
        shapes = grasp_shapes(hand, g)
        assert len(shapes) == sum(len(v) for v in hand.urdf.shapes.values())
        for c in g.contacts:
            link, radius = tips[c.finger]
            centres = [s.pose[:3, 3] for s in shapes
                       if s.link == link and s.shape.kind == 'sphere']
            assert centres, f'no tip sphere on {link}'
            gap = min(np.linalg.norm(np.array(c.position) - p) for p in centres)
            assert abs(gap - radius) < 2e-3, (c.finger, gap, radius)


def test_friction_cone_geometry():
    point, normal, mu = np.array([0.1, 0.0, 0.2]), np.array([0.0, 0.6, 0.8]), 0.4
    cone = friction_cone(point, normal, mu, height=0.03, sections=12)
    assert np.allclose(cone.vertices[0], point)
    rim = cone.vertices[1:] - point
    along = rim @ normal
    assert np.allclose(along, 0.03)
    half_angles = np.arctan2(np.linalg.norm(rim - np.outer(along, normal), axis=1), along)
    assert np.allclose(half_angles, math.atan(mu))
    assert len(cone.faces) == 12


def test_glb_export_loads_back_with_every_part(box_list, tmp_path):
    hand, grasps, mesh = box_list
    scene = grasp_scene(hand, grasps, 0, mesh)
    path = tmp_path / 'grasp.glb'
    path.write_bytes(export_glb(scene))
    loaded = trimesh.load(path)
    assert isinstance(loaded, trimesh.Scene)
    contacts = len(grasps.grasps[0].contacts)
    assert len(loaded.geometry) == 1 + len(scene.hand) + 2 * contacts
    assert np.allclose(loaded.geometry['object'].bounds, mesh.bounds, atol=1e-6)
    with pytest.raises(IndexError, match='no grasp of rank'):
        grasp_scene(hand, grasps, 10 ** 6, mesh)
