"""Physics validation in MuJoCo: the model built from the URDF, the protocol, the verdicts."""
from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.physics.convex import convex_parts
from grasp_planner_ros.core.physics.mjcf import hand_and_object
from grasp_planner_ros.core.physics.protocol import MAX_PENETRATION, PhysicsValidator
from grasp_planner_ros.core.physics.validation import validate_list
from grasp_planner_ros.core.search.planner import PlannerParams, plan

from ...conftest import SHIPPED_OBJECTS
from ...published_hands import write_coupled_hand

MUG = SHIPPED_OBJECTS / 'mug.obj'


@pytest.fixture(scope='module')
def cache(shared_cache):
    return shared_cache  # the mug's convex parts, built once for the session


@pytest.fixture(scope='module')
def allegro(cache):
    result = plan('allegro_right', MUG, 1.0, PlannerParams(positions=30, orientations=72),
                  cache_dir=cache)
    hand = load_hand('allegro_right')
    return result, hand, PhysicsValidator(hand, convex_parts(load_mesh(MUG, 1.0), cache))


def test_convex_parts_are_cached(tmp_path):
    """Decomposed once: a second call reads the entry (a ring: concave, quick)."""
    ring = trimesh.creation.annulus(r_min=0.02, r_max=0.04, height=0.02, sections=24)
    first = convex_parts(ring, tmp_path)
    entry, = (tmp_path / 'convex').glob('*.npz')
    written = entry.stat().st_mtime_ns
    again = convex_parts(ring, tmp_path)
    assert len(first) >= 2
    assert [p.vertices.tolist() for p in again] == [p.vertices.tolist() for p in first]
    assert entry.stat().st_mtime_ns == written and len(list(entry.parent.iterdir())) == 1


def test_convex_parts_cover_the_object(cache):
    mesh = load_mesh(MUG, 1.0)
    first = convex_parts(mesh, cache)
    assert len(first) >= 2
    # Every surface sample of the mug lies within 3 mm of some part (the parts are a cover).
    samples = mesh.sample(2000, seed=4)
    outside = np.min([np.maximum(-p.nearest.signed_distance(samples), 0.0) for p in first],
                     axis=0)  # trimesh: signed distance positive inside
    assert np.percentile(outside, 99) < 3e-3


def test_a_damaged_convex_cache_entry_is_recomputed(tmp_path):
    """A torn entry is recomputed, not a crash (a ring: concave, quick to decompose)."""
    ring = trimesh.creation.annulus(r_min=0.02, r_max=0.04, height=0.02, sections=24)
    first = convex_parts(ring, tmp_path)
    assert len(first) >= 2
    entry, = (tmp_path / 'convex').glob('*.npz')
    data = entry.read_bytes()
    entry.write_bytes(data[:len(data) // 2])
    mended = convex_parts(ring, tmp_path)
    assert [p.vertices.tolist() for p in mended] == [p.vertices.tolist() for p in first]
    assert entry.read_bytes() != data[:len(data) // 2]


def test_mjcf_model_of_a_coupled_hand(tmp_path):
    hand = load_hand(write_coupled_hand(tmp_path))
    sim = hand_and_object(hand, [trimesh.creation.box((0.05, 0.05, 0.05))])
    model = mujoco.MjModel.from_xml_string(sim.xml)
    assert model.njnt == len(hand.joint_names) + 2  # + the hand's and the object's free joints
    assert model.nu == len(sim.actuated) == sum(len(f.joints) for f in hand.fingers)
    assert model.neq == 1 + len(hand.mimic) + len(hand.fixed_joints)
    coefs = {model.joint(int(model.eq_obj1id[i])).name: model.eq_data[i][:2]
             for i in range(model.neq) if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT}
    assert coefs['index_tip2'][1] == pytest.approx(0.2)  # the chain tip2 <- tip1 <- dist
    assert coefs['thumb_opposition'][0] == pytest.approx(hand.fixed_joints['thumb_opposition'])
    assert set(sim.finger_geoms) == {f.name for f in hand.fingers}


def test_allegro_grasps_hold_and_touch_where_listed(allegro):
    result, _, validator = allegro
    outcomes = [validator.validate(g) for g in result.grasps[:8]]
    assert sum(o.success for o in outcomes) >= 7
    assert all(o.penetration < MAX_PENETRATION for o in outcomes)
    touched = sum(o.tips_touching for o in outcomes)
    assert touched >= 0.5 * sum(o.contacts for o in outcomes)
    held = next(o for o in outcomes if o.success)
    assert held.directions_held == 6 and held.max_shift < 0.05 and held.max_turn_deg < 15


def _moved(grasp, offset):
    pose = {'position': list(np.asarray(grasp.palm_pose['position']) + offset),
            'orientation': grasp.palm_pose['orientation']}
    return dataclasses.replace(grasp, palm_pose=pose)


def test_grasps_that_cannot_hold_fail(allegro):
    result, _, validator = allegro
    g = result.grasps[0]
    away = validator.validate(_moved(g, [0.0, 0.0, 0.3]))  # the hand far from the object
    assert not away.success and away.directions_held == 0 and away.tips_touching == 0
    thumb = next(c for c in g.contacts if c.finger == 'thumb')
    into = validator.validate(_moved(g, -0.03 * np.asarray(thumb.normal)))
    assert not into.success and (into.penetration > MAX_PENETRATION or into.directions_held < 6)


def test_validate_list_stores_results_and_summary(allegro, cache):
    result, _, _ = allegro
    doc = dataclasses.replace(result, grasps=[dataclasses.replace(g) for g in result.grasps],
                              stats=dict(result.stats))
    summary = validate_list(doc, 3, cache)
    assert summary['validated'] == 3 and 0 <= summary['held'] <= 3
    assert summary['grasps_per_second'] > 0 and 'DexGraspBench' in summary['protocol']
    assert [g.physics is not None for g in doc.grasps[:4]] == [True, True, True, False]
    assert doc.stats['physics'] == summary
    assert set(doc.grasps[0].physics) == {'success', 'directions_held', 'max_shift',
                                          'max_turn_deg', 'penetration', 'tips_touching',
                                          'contacts'}
