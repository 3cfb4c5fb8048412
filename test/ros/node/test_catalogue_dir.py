"""The node serving the output folder of ``grasp-planner batch`` (parameter catalogue_dir).

The folder is made by the real batch command (local Ray). The node serves its lists as
they are, with the options they were made with (not the node's own frame counts), beside
the objects of object_ids; a folder without an index stops the node with a message.
"""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import rclpy
from grasp_planner_interfaces.srv import GetGrasps

from grasp_planner_ros.core.lists.grasp_list import read_grasp_list

from ...conftest import SHIPPED_OBJECTS
from ..conftest import BIN, NodeProcess, call, wait_for_service, write_params

NAME = 'batch_planner'


@pytest.fixture(scope='module')
def batch_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp('catalogue_dir')
    catalogue = folder / 'catalogue.yaml'
    catalogue.write_text('hands: [sah_right]\npositions: 8\norientations: 16\nobjects:\n'
                         f"  - {{id: mug, mesh: {SHIPPED_OBJECTS / 'mug.obj'}}}\n"
                         f"  - {{id: can, mesh: {SHIPPED_OBJECTS / 'can.stl'}}}\n")
    r = subprocess.run([str(Path(sys.executable).parent / 'grasp-planner'), 'batch',
                        str(catalogue), '--out', str(folder / 'out'), '--workers', '2',
                        '--cache-dir', str(folder / 'worker_cache'), '--no-progress'],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return folder / 'out'


def test_the_node_serves_the_folder_lists_as_made(ros, tmp_path, batch_dir):
    params = write_params(tmp_path / 'p.yaml', node_name='/**', object_ids="['box']",
                          catalogue_dir=str(batch_dir), cache_dir=str(tmp_path / 'cache'),
                          positions=25, orientations=30)
    proc = NodeProcess(params, tmp_path / 'node.log', name=NAME)
    client_node = rclpy.create_node('catalogue_dir_client')
    try:
        proc.wait_ready()
        log = proc.log.read_text()
        assert 'serving 3 objects' in log, log
        for object_id in ('mug', 'can'):  # from the folder: nothing computed
            assert re.search(rf'{object_id}: \d+ grasps loaded from the cache', log), log
        assert re.search(r'box: computing 750 frames', log), log  # the node's own 25 x 30
        client = wait_for_service(client_node, GetGrasps, f'/{NAME}/get_grasps')
        for object_id in ('mug', 'can'):
            listed = read_grasp_list(batch_dir / 'sah_right' / f'{object_id}.json')
            answer = call(client_node, client, GetGrasps.Request(object_id=object_id,
                                                                 max_count=10000))
            assert answer.success, answer.message
            assert answer.total_count == len(listed.grasps) == len(answer.grasps)
            assert answer.grasps[0].palm_pose.header.frame_id == object_id
            got = [list(g.joint_state.position) for g in answer.grasps]
            assert got == [g.joint_positions for g in listed.grasps], object_id
            # Made with 8 x 16 frames, not the node's 25 x 30.
            assert listed.stats['frames'] < 25 * 30
        box = call(client_node, client, GetGrasps.Request(object_id='box', max_count=5))
        assert box.success, box.message
    finally:
        client_node.destroy_node()
        assert proc.stop() == 0, proc.log.read_text()


def test_a_folder_without_index_stops_the_node_with_a_message(tmp_path):
    params = write_params(tmp_path / 'p.yaml', catalogue_dir=str(tmp_path),
                          cache_dir=str(tmp_path / 'c'))
    r = subprocess.run([str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file',
                        str(params)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert 'catalogue_dir' in r.stderr and 'index.jsonl' in r.stderr
    assert 'Traceback' not in r.stderr


def test_a_catalogue_mesh_over_the_byte_limit_stops_the_node(tmp_path, batch_dir):
    """max_mesh_bytes binds on catalogue_dir meshes as on object_ids meshes (exit 2)."""
    mug = (SHIPPED_OBJECTS / 'mug.obj').stat().st_size
    params = write_params(tmp_path / 'p.yaml', catalogue_dir=str(batch_dir),
                          cache_dir=str(tmp_path / 'c'), max_mesh_bytes=mug - 1,
                          object_ids="['box']")
    r = subprocess.run([str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file',
                        str(params)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert "object 'mug'" in r.stderr and 'max_mesh_bytes' in r.stderr, r.stderr
    assert 'Traceback' not in r.stderr
