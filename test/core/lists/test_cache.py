"""Cache entries: round trip, and altered, truncated or foreign entries never served."""
import json

import pytest

from grasp_planner_ros.core.lists.cache import GraspCache, cache_key
from grasp_planner_ros.core.search.planner import PlannerParams, plan

from ...conftest import SHIPPED_OBJECTS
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


@pytest.fixture(scope='module')
def workspace_entry(tmp_path_factory):
    """A workspace cache entry of the tri_finger hand and its good bytes."""
    from grasp_planner_ros.core.hand.model import load_hand
    from grasp_planner_ros.core.search.models.workspace import WorkspaceParams
    from grasp_planner_ros.core.search.models.workspace_cache import load_workspaces
    cache = tmp_path_factory.mktemp('ws')
    hand = load_hand('tri_finger')
    good = load_workspaces(hand, WorkspaceParams(), cache)
    (entry,) = (cache / 'workspaces').glob('*.npz')
    return hand, cache, entry, entry.read_bytes(), good


@pytest.mark.parametrize('damage', ['truncate', 'flip', 'garbage', 'empty', 'foreign'])
def test_damaged_workspace_entries_are_recomputed_never_used(workspace_entry, caplog, damage):
    """Item 1 of the audit: a damaged npz raised BadZipFile and planning crashed."""
    import io

    import numpy as np

    from grasp_planner_ros.core.search.models.workspace import WorkspaceParams
    from grasp_planner_ros.core.search.models.workspace_cache import load_workspaces
    hand, cache, entry, data, good = workspace_entry
    if damage == 'truncate':
        entry.write_bytes(data[:len(data) // 2])
    elif damage == 'flip':  # one bit inside the array data: only the checksum sees it
        with np.load(io.BytesIO(data)) as arrays:
            names = {n: arrays[n] for n in arrays.files}
        names['c0'] = names['c0'].copy()
        names['c0'].flat[0] += 1e-3
        buffer = io.BytesIO()
        np.savez(buffer, **names)
        entry.write_bytes(buffer.getvalue())
    elif damage == 'garbage':
        entry.write_bytes(b'PK\x03\x04' + bytes(range(256)) * 4)
    elif damage == 'empty':
        entry.write_bytes(b'')
    else:  # a valid npz of other arrays (no checksum)
        buffer = io.BytesIO()
        np.savez(buffer, c0=np.zeros(3))
        entry.write_bytes(buffer.getvalue())
    with caplog.at_level('WARNING'):
        again = load_workspaces(hand, WorkspaceParams(), cache)
    assert 'recomputing workspace cache' in caplog.text
    for a, b in zip(again, good):
        assert np.array_equal(a.centres, b.centres) and np.array_equal(a.radii, b.radii)
    assert entry.read_bytes() != b'' and load_workspaces(hand, WorkspaceParams(), cache)


def test_symlinked_workspace_entry_is_refused_and_replaced(workspace_entry, tmp_path, caplog):
    from grasp_planner_ros.core.search.models.workspace import WorkspaceParams
    from grasp_planner_ros.core.search.models.workspace_cache import load_workspaces
    hand, cache, entry, data, _ = workspace_entry
    outside = tmp_path / 'planted.npz'
    outside.write_bytes(data)
    entry.unlink()
    entry.symlink_to(outside)
    with caplog.at_level('WARNING'):
        load_workspaces(hand, WorkspaceParams(), cache)
    assert 'refusing workspace cache' in caplog.text
    assert not entry.is_symlink() and entry.is_file() and outside.read_bytes() == data
