"""Hand models kept in memory: reused while their entry file is unchanged, never after."""
import os
import time

import numpy as np
import pytest

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.search.models import workspace_cache
from grasp_planner_ros.core.search.models.workspace import WorkspaceParams
from grasp_planner_ros.core.search.models.workspace_cache import load_hand_models


@pytest.fixture
def entry(tmp_path, monkeypatch):
    """The tri_finger hand, a cache holding its models (entry file aged 10 s), no models kept."""
    monkeypatch.setattr(workspace_cache, '_kept', type(workspace_cache._kept)())
    hand = load_hand('tri_finger')
    load_hand_models(hand, WorkspaceParams(), tmp_path)
    (path,) = (tmp_path / 'workspaces').glob('*.npz')
    old = time.time() - 10.0
    os.utime(path, (old, old))
    return hand, tmp_path, path


def test_a_settled_entry_is_read_once_and_its_arrays_are_read_only(entry):
    hand, cache, _ = entry
    first = load_hand_models(hand, WorkspaceParams(), cache)
    again = load_hand_models(hand, WorkspaceParams(), cache)
    assert again[0] is first[0] and again[1] is first[1]
    with pytest.raises(ValueError):
        first[0][0].reach.steps[0] = 0.0  # shared between plans: read-only


def test_an_entry_rewritten_in_place_is_read_and_checked_again(entry, caplog):
    hand, cache, path = entry
    first = load_hand_models(hand, WorkspaceParams(), cache)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF  # same size, one byte altered
    path.write_bytes(bytes(data))
    with caplog.at_level('WARNING'):
        again = load_hand_models(hand, WorkspaceParams(), cache)
    assert 'recomputing workspace cache' in caplog.text
    assert again[0] is not first[0]
    np.testing.assert_array_equal(again[0][0].centres, first[0][0].centres)


def test_a_fresh_entry_is_not_kept(entry):
    hand, cache, path = entry
    now = time.time()
    os.utime(path, (now, now))  # as if written this instant: a rewrite could keep its time
    first = load_hand_models(hand, WorkspaceParams(), cache)
    assert load_hand_models(hand, WorkspaceParams(), cache)[0] is not first[0]
