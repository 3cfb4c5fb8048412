#!/usr/bin/env python3
"""Register this package in a prefix's ament index as a colcon install would, by links.

    python tools/register_ament.py PREFIX      # make setup: PREFIX = .venv

Writes what ``ros2 run``, ``ros2 launch`` and ``ros2 pkg prefix`` look up: the package
marker ``share/ament_index/resource_index/packages/grasp_planner_ros``,
``share/grasp_planner_ros/{package.xml,launch/*,config/*}`` (links to this checkout's
files, so an edit shows at once, like ``colcon build --symlink-install``; folders are
real, as ``ros2 launch`` walks them without following links) and
``lib/grasp_planner_ros/<executable>`` (links to the venv's console scripts). Then
``<site-packages>/grasp_planner_ros_ament.pth`` appends PREFIX to AMENT_PREFIX_PATH in
every Python of that prefix (the ROS tools are Python console scripts) when it is not
there, as sourcing the prefix's ``setup.sh`` would: nothing to source, and a workspace
sourced on top (a colcon install) still overlays it. Run again: the same result.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

PACKAGE = 'grasp_planner_ros'
ROOT = Path(__file__).resolve().parents[1]
EXECUTABLES = ('grasp_planner_node', 'grasp_planner_lifecycle_node', 'grasp-planner',
               'grasp_planner_demo', 'grasp_planner_soak')
PTH = ("import os, sys; _p = [q for q in os.environ.get('AMENT_PREFIX_PATH', '').split(':') "
       "if q]; sys.prefix in _p or os.environ.__setitem__('AMENT_PREFIX_PATH', ':'.join(_p "
       "+ [sys.prefix]))\n")


def _link(target: Path, link: Path) -> None:
    """Make ``link`` point at ``target`` (relative), replacing what was there."""
    link.parent.mkdir(parents=True, exist_ok=True)
    if link.is_symlink() or link.is_file():
        link.unlink()
    link.symlink_to(os.path.relpath(target, link.parent))


def register(prefix: Path) -> None:
    """Write the index entries, links and the .pth hook into ``prefix`` (module doc)."""
    marker = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE
    marker.parent.mkdir(parents=True, exist_ok=True)
    marker.write_text('')
    share = prefix / 'share' / PACKAGE
    _link(ROOT / 'package.xml', share / 'package.xml')
    for folder, pattern in (('launch', '*.launch.py'), ('config', '*.yaml')):
        if (share / folder).is_symlink():
            (share / folder).unlink()
        for old in (share / folder).glob('*'):
            old.unlink()
        for path in sorted((ROOT / folder).glob(pattern)):
            _link(path, share / folder / path.name)
    for exe in EXECUTABLES:
        script = prefix / 'bin' / exe
        if not os.access(script, os.X_OK):
            sys.exit(f'register_ament: {script}: not an executable (install the package '
                     'into the prefix first)')
        _link(script, prefix / 'lib' / PACKAGE / exe)
    version = f'python{sys.version_info.major}.{sys.version_info.minor}'
    (prefix / 'lib' / version / 'site-packages' / f'{PACKAGE}_ament.pth').write_text(PTH)


if __name__ == '__main__':
    if len(sys.argv) != 2 or not Path(sys.argv[1]).is_dir():
        sys.exit('usage: register_ament.py PREFIX (an existing folder, e.g. .venv)')
    register(Path(sys.argv[1]).resolve())
