"""Cache entries: round trip, and altered, truncated or foreign entries never served."""
import json

import pytest

from grasp_planner_ros.core.cache import GraspCache, cache_key
from grasp_planner_ros.core.planner import PlannerParams, plan

from ..conftest import SHIPPED_OBJECTS
from .test_grasp_list import sample_list


def test_round_trip_and_key(tmp_path):
    cache = GraspCache(tmp_path)
    path = cache.store('k1', sample_list())
    assert cache.load('k1') == sample_list()
    assert json.loads(path.read_text())['format'] == 'grasp_planner_ros/cache_entry'
    assert cache.load('absent') is None
    a = tmp_path / 'a.txt'
    a.write_text('x')
    assert cache_key([a], {'p': 1}) != cache_key([a], {'p': 2})
    k = cache_key([a], {'p': 1})
    a.write_text('y')
    assert cache_key([a], {'p': 1}) != k


@pytest.mark.parametrize('damage', ['alter', 'truncate', 'version', 'garbage'])
def test_damaged_entries_are_reported_and_not_served(tmp_path, caplog, damage):
    cache = GraspCache(tmp_path)
    path = cache.store('k', sample_list())
    entry = json.loads(path.read_text())
    if damage == 'alter':
        entry['grasp_list']['grasps'][0]['joint_positions'][0] += 0.5
        path.write_text(json.dumps(entry))
    elif damage == 'truncate':
        path.write_text(path.read_text()[:len(path.read_text()) // 2])
    elif damage == 'version':
        entry['version'] = 99
        path.write_text(json.dumps(entry))
    else:
        path.write_bytes(b'\xff\xfe\x00 not json')
    assert cache.load('k') is None
    assert 'invalid' in caplog.text and str(path) in caplog.text


def test_plan_recomputes_over_a_corrupt_entry(tmp_path):
    params = PlannerParams(positions=15, orientations=20)
    mug = SHIPPED_OBJECTS / 'mug.obj'
    first = plan('sah_right', mug, 1.0, params, cache_dir=tmp_path)
    [entry] = tmp_path.glob('*.json')
    doc = json.loads(entry.read_text())
    doc['grasp_list']['grasps'][0]['quality'] = 99.0
    entry.write_text(json.dumps(doc))
    again = plan('sah_right', mug, 1.0, params, cache_dir=tmp_path)
    assert again.stats['cached'] is False
    assert [g.quality for g in again.grasps] == [g.quality for g in first.grasps]
    third = plan('sah_right', mug, 1.0, params, cache_dir=tmp_path)
    assert third.stats['cached'] is True


def test_symlinked_entry_is_refused_and_replaced_by_a_real_file(tmp_path, caplog):
    outside = tmp_path / 'outside'
    outside.mkdir()
    cache = GraspCache(tmp_path / 'cache')
    real = cache.store('k', sample_list())
    planted = sample_list()
    planted.grasps[0].quality = 0.01
    target = GraspCache(outside).store('k', planted)  # valid, but outside the cache folder
    planted_text = target.read_text()
    real.unlink()
    real.symlink_to(target)
    assert cache.load('k') is None
    assert 'not a regular file' in caplog.text
    cache.store('k', sample_list())  # the rename replaces the link, not its target
    assert not real.is_symlink() and cache.load('k') == sample_list()
    assert target.read_text() == planted_text
