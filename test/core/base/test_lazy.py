"""Lazy modules: the planning path imports its heavy dependencies only when it uses them.

Each check runs in a fresh interpreter (a module imported by another test would hide a
regression here).
"""
import json
import subprocess
import sys

import pytest

from grasp_planner_ros.core.base.lazy import lazy_module

HEAVY = ['networkx', 'trimesh', 'scipy.spatial', 'scipy.sparse', 'scipy.linalg', 'scipy.optimize',
         'scipy.ndimage', 'rclpy', 'mujoco', 'ray', 'manifold3d', 'matplotlib']


def _loaded_after(code: str) -> dict[str, bool]:
    """Run ``code`` in a new interpreter; return which HEAVY modules are executed."""
    probe = (f'{code}\nimport json, sys, types\n'
             'def real(m):\n'
             '    return m is not None and type(m) is types.ModuleType\n'
             f'print(json.dumps({{k: real(sys.modules.get(k)) for k in {HEAVY!r}}}))\n')
    out = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                         timeout=300, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def test_importing_the_planner_loads_no_heavy_module():
    loaded = _loaded_after('import grasp_planner_ros.core.search.planner')
    assert not any(loaded.values()), [k for k, v in loaded.items() if v]


def test_a_cached_list_is_served_without_any_heavy_module(tmp_path):
    """plan() of a list in the cache: the hand is read, the key computed, the list loaded.

    (The SAH's URDF has primitive shapes only: a hand with mesh links loads trimesh.)
    """
    from grasp_planner_ros.core.base.resources import SHIPPED_OBJECTS
    from grasp_planner_ros.core.search.planner import PlannerParams, plan
    mug = SHIPPED_OBJECTS / 'mug.obj'
    planned = plan('sah_right', mug, 1.0, PlannerParams(positions=4, orientations=6),
                   cache_dir=tmp_path)
    code = ('from grasp_planner_ros.core.search.planner import PlannerParams, plan\n'
            f'r = plan("sah_right", {str(mug)!r}, 1.0, PlannerParams(positions=4, '
            f'orientations=6), cache_dir={str(tmp_path)!r})\n'
            f'assert r.stats["cached"] and len(r.grasps) == {len(planned.grasps)}')
    loaded = _loaded_after(code)
    assert not any(loaded.values()), [k for k, v in loaded.items() if v]


def test_a_lazy_module_loads_on_first_use_and_names_a_missing_one():
    code = ('from grasp_planner_ros.core.base.lazy import lazy_module\n'
            'nx = lazy_module("networkx")\n'
            'import sys, types\n'
            'assert type(sys.modules["networkx"]) is not types.ModuleType\n'
            'assert nx.Graph().number_of_nodes() == 0\n')
    assert _loaded_after(code)['networkx']
    with pytest.raises(ModuleNotFoundError, match="'no_such_module_here'"):
        lazy_module('no_such_module_here')


def test_import_now_loads_every_pending_module():
    code = ('from grasp_planner_ros.core.base import lazy\n'
            'lazy.lazy_module("networkx")\n'
            'lazy.import_now()\n')
    assert _loaded_after(code)['networkx']
