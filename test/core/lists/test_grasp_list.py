"""Grasp list file: round trip, validation, atomic writes."""
import json
import os
import stat
from dataclasses import asdict

import pytest

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.lists.grasp_list import (Contact, Grasp, GraspList, atomic_write_bytes,
                                                     atomic_write_text, read_grasp_list,
                                                     write_grasp_list)


def sample_list() -> GraspList:
    g = Grasp(0, {'position': [0.1, 0.2, 0.3], 'orientation': [0.0, 0.0, 0.0, 1.0]},
              ['a', 'b'], [0.1, -0.2],
              [Contact('thumb', [0.0, 0.0, 0.01], [0.0, 0.0, 1.0], 0.9, 'thumb_distal')], 0.9)
    return GraspList({'name': 'h', 'urdf': '/h.urdf', 'root_link': 'palm', 'fingers': []},
                     {'name': 'o', 'mesh': '/o.stl', 'scale': 1.0}, 0.5, [g], {'frames': 1})


def executable_list() -> GraspList:
    """sample_list with version 2's postures, approach and a physics result."""
    doc = sample_list()
    doc.grasps[0].pre_grasp_positions = [0.0, -0.1]
    doc.grasps[0].squeeze_positions = [0.2, -0.3]
    doc.grasps[0].approach = {'direction': [0.0, 0.0, 1.0], 'distance': 0.1,
                              'min_distance': 0.05}
    doc.grasps[0].physics = {'success': True, 'directions_held': 6}
    return doc


def test_round_trip(tmp_path):
    path = tmp_path / 'list.json'
    write_grasp_list(executable_list(), path)
    doc = json.loads(path.read_text())
    assert doc['format'] == 'grasp_planner_ros/grasp_list' and doc['version'] == 3
    assert doc['grasps'][0]['squeeze_positions'] == [0.2, -0.3]
    assert doc['grasps'][0]['contacts'][0]['link'] == 'thumb_distal'
    assert read_grasp_list(path) == executable_list()


def test_document_is_the_dataclass_fields_and_one_line_per_grasp(tmp_path):
    """to_dict is asdict (every field, in order, copied) and the file has a line per grasp."""
    grasps = executable_list()
    grasps.grasps.append(sample_list().grasps[0])
    doc = grasps.to_dict()
    assert doc == {'format': 'grasp_planner_ros/grasp_list', 'version': 3, **asdict(grasps)}
    assert list(doc['grasps'][0]) == list(asdict(grasps.grasps[0]))
    doc['grasps'][0]['approach']['distance'] = 9.0  # a copy: the list is unchanged
    doc['grasps'][0]['contacts'][0]['position'][0] = 9.0
    assert grasps.grasps[0].approach['distance'] == 0.1
    assert grasps.grasps[0].contacts[0].position[0] == 0.0
    path = tmp_path / 'list.json'
    write_grasp_list(grasps, path)
    lines = path.read_text().splitlines()
    assert sum(line.lstrip().startswith('{"rank"') for line in lines) == 2
    assert read_grasp_list(path) == grasps


def test_version_1_lists_are_still_read(tmp_path):
    doc = sample_list().to_dict()
    doc['version'] = 1
    for key in ('pre_grasp_positions', 'squeeze_positions', 'approach', 'physics'):
        del doc['grasps'][0][key]
    del doc['grasps'][0]['contacts'][0]['link']
    path = tmp_path / 'v1.json'
    path.write_text(json.dumps(doc))
    expected = sample_list()
    expected.grasps[0].contacts[0].link = ''
    assert read_grasp_list(path) == expected


def test_version_2_lists_are_read_with_contacts_naming_no_link(tmp_path):
    """Version 2 had fingertip contacts only, without ``link``: read, the link empty."""
    doc = executable_list().to_dict()
    doc['version'] = 2
    del doc['grasps'][0]['contacts'][0]['link']
    path = tmp_path / 'v2.json'
    path.write_text(json.dumps(doc))
    read = read_grasp_list(path)
    assert read.grasps[0].contacts[0].link == ''
    assert read.grasps[0].squeeze_positions == [0.2, -0.3]
    doc['version'] = 4
    path.write_text(json.dumps(doc))
    with pytest.raises(PlannerInputError, match='unsupported grasp list version 4'):
        read_grasp_list(path)


def test_postures_must_name_every_joint(tmp_path):
    doc = executable_list().to_dict()
    doc['grasps'][0]['pre_grasp_positions'] = [0.0]
    path = tmp_path / 'short.json'
    path.write_text(json.dumps(doc))
    with pytest.raises(PlannerInputError, match='pre_grasp_positions'):
        read_grasp_list(path)


@pytest.mark.parametrize('mutate,message', [
    (lambda d: d.update(format='other'), 'not a grasp list'),
    (lambda d: d.update(version=99), 'unsupported grasp list version'),
    (lambda d: d['grasps'][0]['palm_pose'].update(position=[0, 'x', 0]), 'finite numbers'),
    (lambda d: d['grasps'][0].pop('contacts'), 'malformed'),
])
def test_invalid_documents(tmp_path, mutate, message):
    doc = sample_list().to_dict()
    mutate(doc)
    path = tmp_path / 'bad.json'
    path.write_text(json.dumps(doc))
    with pytest.raises(PlannerInputError, match=message):
        read_grasp_list(path)


def test_truncated_file(tmp_path):
    path = tmp_path / 'cut.json'
    path.write_text(json.dumps(sample_list().to_dict())[:50])
    with pytest.raises(PlannerInputError, match='not valid JSON'):
        read_grasp_list(path)


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    path = tmp_path / 'x.txt'
    atomic_write_text(path, 'old')

    with pytest.raises(TypeError):
        atomic_write_bytes(path, 12345)  # not bytes: the write fails half way
    assert path.read_text() == 'old'
    assert [p.name for p in tmp_path.iterdir()] == ['x.txt']


def test_written_files_get_the_usual_permissions(tmp_path):
    umask = os.umask(0o022)
    os.umask(umask)
    path = tmp_path / 'list.json'
    write_grasp_list(sample_list(), path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
