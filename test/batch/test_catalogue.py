"""Batch catalogues: YAML files and folders of meshes, and the errors that name the entry."""
from __future__ import annotations

from pathlib import Path

import pytest

from grasp_planner_ros.batch.catalogue import read_catalogue
from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.base.resources import SHIPPED_OBJECTS

SHARED = Path(__file__).resolve().parents[3] / 'shared' / 'objects'


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / 'catalogue.yaml'
    path.write_text(text)
    return path


def test_yaml_catalogue_paths_names_and_options(tmp_path):
    (tmp_path / 'meshes').mkdir()
    (tmp_path / 'meshes' / 'part.stl').write_bytes((SHIPPED_OBJECTS / 'box.stl').read_bytes())
    cat = read_catalogue(_write(tmp_path, f"""
hands: [sah_right]
positions: 7
orientations: 9
friction: 0.4
objects:
  - {{id: part, mesh: meshes/part.stl, scale: 2}}
  - {{id: mug, mesh: mug}}
  - {{id: horse, mesh: {SHARED / 'horse.off'}}}
  - {{id: gone, mesh: meshes/gone.stl}}
"""))
    assert cat.hands == ['sah_right']
    assert [o.id for o in cat.objects] == ['part', 'mug', 'horse', 'gone']
    assert cat.objects[0].mesh == (tmp_path / 'meshes' / 'part.stl').resolve()
    assert cat.objects[0].scale == 2.0
    assert cat.objects[1].mesh == (SHIPPED_OBJECTS / 'mug.obj').resolve()
    assert cat.objects[3].mesh == (tmp_path / 'meshes' / 'gone.stl').resolve()  # fails later
    params = cat.params()
    assert (params.positions, params.orientations, params.friction) == (7, 9, 0.4)
    assert len(cat.pairs()) == 4


def test_a_folder_of_meshes_and_command_line_overrides(tmp_path):
    for name in ('a.stl', 'b.obj'):
        (tmp_path / name).write_bytes((SHIPPED_OBJECTS / 'box.stl').read_bytes())
    (tmp_path / 'notes.txt').write_text('not a mesh')
    cat = read_catalogue(tmp_path, ['sah_right', 'tri_finger'], {'positions': 3})
    assert [o.id for o in cat.objects] == ['a', 'b']
    assert cat.hands == ['sah_right', 'tri_finger'] and cat.options == {'positions': 3}
    assert len(cat.pairs()) == 4
    assert read_catalogue(tmp_path).hands == ['sah_right']


@pytest.mark.parametrize('text, named, problem', [
    ('objects: [{id: a, mesh: m.stl}]\nfrobnicate: 3\n', 'frobnicate', 'unknown option'),
    ('objects: [{id: a, mesh: m.stl}]\npositions: 0\n', 'positions', 'positive integer'),
    ('objects: [{id: a/b, mesh: m.stl}]\n', 'objects[0]', 'letters, digits'),
    ('objects: [{id: a, mesh: m.stl}, {id: a, mesh: n.stl}]\n', 'objects', 'twice'),
    ('objects: [{id: a, mesh: m.stl, scale: -1}]\n', 'objects[0]', 'scale'),
    ('objects: [{id: a, mesh: m.stl, colour: red}]\n', 'objects[0]', 'unknown keys'),
    ('hands: [no_such_hand]\nobjects: [{id: a, mesh: m.stl}]\n', 'hands', 'no such'),
    ('hands: sah_right\nobjects: [{id: a, mesh: m.stl}]\n', 'hands', 'expected a list'),
    ('objects: []\n', 'objects', 'non-empty'),
    ('[1, 2]\n', 'catalogue.yaml', 'mapping'),
])
def test_bad_catalogues_are_refused_naming_the_entry(tmp_path, text, named, problem):
    with pytest.raises(PlannerInputError) as err:
        read_catalogue(_write(tmp_path, text))
    assert named in str(err.value) and problem in str(err.value), str(err.value)


def test_missing_catalogue_and_empty_folder(tmp_path):
    with pytest.raises(PlannerInputError, match='catalogue not found'):
        read_catalogue(tmp_path / 'nothing.yaml')
    with pytest.raises(PlannerInputError, match='no mesh files'):
        read_catalogue(tmp_path)
