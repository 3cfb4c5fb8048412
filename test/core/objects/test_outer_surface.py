"""Objects as CAD exports come: grasps on the outer surface of open, hollow, multi-body parts.

Where each contact lies is checked against the parts' analytic geometry (test/cad_meshes.py),
not against the planner's outer-surface estimate; the test checker does the rest (tips on
the contacts, no penetration, force closure from the mesh's normals).
"""
from __future__ import annotations

import numpy as np
import pytest

from grasp_planner_ros.core.objects.model import load_object, mesh_summary
from grasp_planner_ros.core.search.planner import PlannerParams, plan

from ...cad_meshes import BRICK, brick, crossed_boxes, scanned_sphere
from ...grasp_checker import GraspChecker

SAH_TIP = 0.013  # fingertip radius (m): the sharp-edge distance of the SAH lists


def planned(tmp_path, mesh, name: str, positions: int = 27, orientations: int = 72):
    path = tmp_path / f'{name}.stl'
    mesh.export(path)
    from grasp_planner_ros.core.objects.model import load_mesh
    result = plan('sah_right', path, 1.0, PlannerParams(positions=positions,
                                                        orientations=orientations))
    checker = GraspChecker(result, load_mesh(path, 1.0))
    problems = {g.rank: checker.problems(g) for g in result.grasps}
    assert {k: v for k, v in problems.items() if v} == {}
    return path, result


def brick_place(p: np.ndarray) -> str:
    """Where a point of the brick lies: 'side', 'top', 'stud_top', or 'inner' otherwise."""
    b = BRICK
    (hx, hy), height = np.array(b['size']) / 2, b['height']
    x, y, z = p
    on_side = (abs(abs(x) - hx) < 1e-4 and abs(y) <= hy) or \
        (abs(abs(y) - hy) < 1e-4 and abs(x) <= hx)
    if on_side and -1e-4 <= z <= height + 1e-4:
        return 'side'
    if abs(z - height) < 1e-4 and abs(x) <= hx and abs(y) <= hy:
        return 'top'
    if abs(z - height - b['stud_height']) < 1e-4:
        return 'stud_top'
    return 'inner'


def brick_crease_distance(p: np.ndarray) -> float:
    """Distance (m) from a point on the brick's outer surface to the part's creases.

    A side face is bounded by the vertical corners, the bottom rim and the top edge; the
    top by its four edges and the studs' top rims.
    """
    b = BRICK
    (hx, hy), height, r = np.array(b['size']) / 2, b['height'], b['stud']
    x, y, z = p
    if brick_place(p) == 'side':
        across = hy - abs(y) if abs(abs(x) - hx) < 1e-4 else hx - abs(x)
        return min(across, z, height - z)
    rims = [np.hypot(np.hypot(x - sx, y - sy) - r, height + b['stud_height'] - z)
            for sx, sy in b['studs']]
    return min([hx - abs(x), hy - abs(y)] + rims)


def test_hollow_open_brick_yields_grasps_on_its_outer_surface_only(tmp_path):
    mesh = brick()
    assert mesh.body_count == 14 and len(mesh.faces) > 1500
    _, result = planned(tmp_path, mesh, 'brick', orientations=63)
    # 32 positions x 63 orientations = 2016 frames; before: 9 (whole walls lost), 30 (the
    # tip radius from every crease)
    assert len(result.grasps) >= 50, result.stats['stages']
    contacts = [np.array(c.position) for g in result.grasps for c in g.contacts]
    places = [brick_place(p) for p in contacts]
    assert 'inner' not in places and {'side'} <= set(places)
    gaps = np.array([brick_crease_distance(p) for p in contacts])
    side = np.array([p == 'side' for p in places])
    # The part's real creases are respected: half the tip radius on the flat side walls
    # (filters.clear_of_sharp_edges), the whole radius elsewhere (the studded top).
    assert gaps[side].min() >= 0.999 * 0.5 * SAH_TIP
    assert gaps[~side].min(initial=1.0) >= 0.999 * SAH_TIP
    assert gaps[side].min() < 0.9 * SAH_TIP  # the flat-crease rule is what is used
    report = result.stats['object']
    assert report['outer_estimate'] and report['outer_samples'] < report['samples']
    assert report['outer_sharp_edges'] < report['sharp_edges']  # shell borders dropped
    text = mesh_summary(report)
    assert 'shell(s)' in text and 'excluded as inner' in text
    assert report['flat_candidates'] > 0 and f"{report['candidates']} of" in text
    assert '6.5 mm on flat faces' in text


def test_crossed_shells_exclude_what_lies_inside_the_other(tmp_path):
    path = tmp_path / 'crossed.stl'
    crossed_boxes().export(path)
    obj = load_object(path, sample_step=0.0039)
    p, outer = obj.samples.points, obj.samples.outer
    in_cube = np.all(np.abs(p) < 0.03 - 5e-4, axis=1)
    in_bar = (np.abs(p[:, 0]) < 0.05 - 5e-4) & np.all(np.abs(p[:, 1:]) < 0.01 - 5e-4, axis=1)
    inside = in_cube | in_bar
    assert inside.sum() > 20 and not np.any(outer & inside)
    assert outer[~inside].mean() > 0.95
    _, result = planned(tmp_path, crossed_boxes(), 'crossed')
    assert len(result.grasps) > 10
    for g in result.grasps:
        for c in g.contacts:
            q = np.abs(np.array(c.position))
            assert not (np.all(q < 0.03 - 5e-4) or (q[0] < 0.05 - 5e-4 and
                                                    np.all(q[1:] < 0.01 - 5e-4)))


def test_scanned_mesh_with_holes_keeps_its_surface(tmp_path):
    mesh = scanned_sphere()
    assert not mesh.is_watertight
    path = tmp_path / 'scan.stl'
    mesh.export(path)
    obj = load_object(path, sample_step=0.0039)
    assert obj.samples.outer.mean() > 0.95  # holes do not make the outside an inside
    _, result = planned(tmp_path, mesh, 'scan', positions=20, orientations=40)
    assert len(result.grasps) > 10
    radii = [np.linalg.norm(c.position) for g in result.grasps for c in g.contacts]
    assert abs(min(radii) - 0.04) < 2e-3 and abs(max(radii) - 0.04) < 1e-4


@pytest.mark.parametrize('name', ['box.stl', 'can.stl'])
def test_one_watertight_body_is_all_outer(name):
    from ...conftest import SHIPPED_OBJECTS
    obj = load_object(SHIPPED_OBJECTS / name, sample_step=0.004)
    assert not obj.report['outer_estimate'] and obj.samples.outer.all()


def test_a_link_wholly_inside_an_open_scan_is_a_collision(tmp_path):
    """fcl sees crossing surfaces only: a hand inside a holed scan must still be caught."""
    import trimesh

    from grasp_planner_ros.core.hand.model import load_hand
    from grasp_planner_ros.core.search.models.collision import HandCollider
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.2)
    keep = np.random.default_rng(1).random(len(sphere.faces)) >= 0.02  # 2 % missing
    scan = trimesh.Trimesh(sphere.vertices, sphere.faces[keep], process=False)
    assert not scan.is_watertight
    path = tmp_path / 'big_scan.stl'
    scan.export(path)
    obj = load_object(path, sample_step=0.02)
    rng = np.random.default_rng(2)
    probe = rng.uniform(-0.2, 0.2, (2000, 3))
    radius = np.linalg.norm(probe, axis=1)
    enclosed = obj.enclosed(probe)
    assert not np.any(enclosed & (radius > 0.2)) and enclosed[radius < 0.17].all()
    hand = load_hand('sah_right')
    rest = hand.rest_q
    centre = np.eye(4)  # the hand at the scan's centre: every link 10 cm or more inside
    with_fill = HandCollider(hand, obj.mesh, interior=obj.interior)
    fcl_only = HandCollider(hand, obj.mesh)
    assert not fcl_only.palm_collides(centre, rest)  # what the planner saw before
    assert with_fill.palm_collides(centre, rest)
    outside = np.eye(4)
    outside[:3, 3] = [0.5, 0.0, 0.0]
    assert not with_fill.palm_collides(outside, rest)
    # The fingers curled in (free postures: rest, open, 1/4, 1/2, 3/4, curled, wide) lie
    # wholly inside from the scan's centre: each finger's own test sees it, the search's
    # one test for the whole hand at the end too, and neither does without the fill.
    curled = hand.free_postures[5]
    for fi in (1, 2, 3):
        assert not with_fill.finger_collides(centre, curled, fi, [], inside=False)
        assert with_fill.finger_collides(centre, curled, fi, [])
        assert not with_fill.finger_collides(outside, curled, fi, [])
    assert with_fill.fingers_inside(centre, curled)
    assert not with_fill.fingers_inside(outside, curled)
    assert not fcl_only.fingers_inside(centre, curled)
