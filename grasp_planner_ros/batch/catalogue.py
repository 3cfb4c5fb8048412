"""A batch catalogue: the hands, the objects and the planner options of one batch run.

Read from a YAML file::

    hands: [sah_right, path/to/hand.yaml]
    positions: 30
    orientations: 72
    objects:
      - {id: horse, mesh: path/to/horse.off, scale: 1.0}

(every other top-level key is a PlannerParams field: friction, ranking, joint_margin,
...), or from a folder of meshes (every mesh file in it, id = file stem, scale 1, the
hands and options of the command line). Relative paths are relative to the YAML file's
folder; bare names resolve to the shipped hands and objects as on the command line.
Nothing here imports Ray or ROS.
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..core.base.errors import PlannerInputError
from ..core.base.resources import SHIPPED_HANDS, resolve_object, resolve_shipped
from ..core.search.planner import PlannerParams

MESH_SUFFIXES = ('.stl', '.obj', '.off', '.ply', '.glb', '.gltf', '.dae')
ID_PATTERN = re.compile(r'[A-Za-z0-9_][A-Za-z0-9_.-]{0,127}')  # also a file name
# Options a catalogue may set: the PlannerParams fields with a plain value.
OPTIONS = tuple(f.name for f in dataclasses.fields(PlannerParams) if f.name != 'workspace')


@dataclass(frozen=True)
class CatalogueObject:
    """One object of a catalogue: id (a file name), mesh path, scale to metres."""

    id: str
    mesh: Path
    scale: float = 1.0


@dataclass
class Catalogue:
    """Hands (descriptions as given: shipped names or paths), objects, planner options."""

    hands: list[str]
    objects: list[CatalogueObject]
    options: dict[str, Any] = field(default_factory=dict)

    def params(self) -> PlannerParams:
        """Return the planner parameters of the options (PlannerInputError names a bad one)."""
        params = PlannerParams(**self.options)
        params.validate()
        return params

    def pairs(self) -> list[tuple[str, CatalogueObject]]:
        """Every (hand, object) pair, hands outer."""
        return [(h, o) for h in self.hands for o in self.objects]


def _where(source: Path, what: str) -> str:
    return f'{source}: {what}'


def _hand(value: Any, base: Path, source: Path) -> str:
    """Return a shipped hand's name as given (it resolves on every node), else its path."""
    if not isinstance(value, str) or not value:
        raise PlannerInputError(_where(source, 'hands'), f'expected hand names or paths, got '
                                f'{value!r}')
    if resolve_shipped(SHIPPED_HANDS, value) != Path(value):
        return value
    path = (base / Path(value).expanduser()).resolve()
    if not path.is_file():
        raise PlannerInputError(_where(source, 'hands'), f'hand {value!r}: no such shipped '
                                'hand or description file')
    return str(path)


def _object(item: Any, base: Path, source: Path, index: int) -> CatalogueObject:
    where = _where(source, f'objects[{index}]')
    if not isinstance(item, dict):
        raise PlannerInputError(where, f'expected a mapping with id, mesh, scale; got {item!r}')
    unknown = set(item) - {'id', 'mesh', 'scale'}
    if unknown:
        raise PlannerInputError(where, f'unknown keys {sorted(unknown)} (id, mesh, scale)')
    object_id, mesh = item.get('id'), item.get('mesh')
    if not isinstance(object_id, str) or not ID_PATTERN.fullmatch(object_id):
        raise PlannerInputError(where, f'id {object_id!r}: letters, digits, _ . - only (it '
                                'names the list file), at most 128 characters')
    if not isinstance(mesh, str) or not mesh:
        raise PlannerInputError(where, f'mesh: expected a path, got {mesh!r}')
    scale = item.get('scale', 1.0)
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) \
            or not math.isfinite(scale) or scale <= 0:
        raise PlannerInputError(where, f'scale must be a positive number, got {scale!r}')
    path = base / Path(mesh).expanduser()  # an absolute path stays as it is
    if not path.exists() and resolve_object(mesh).is_file():
        path = resolve_object(mesh)  # a shipped object's name
    # A missing mesh is not an error here: its pairs are recorded as failed.
    return CatalogueObject(object_id, path.resolve(), float(scale))


def _options(doc: dict[str, Any], source: Path) -> dict[str, Any]:
    options = {k: v for k, v in doc.items() if k not in ('hands', 'objects')}
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise PlannerInputError(_where(source, unknown[0]), 'unknown option; a catalogue may '
                                f'set hands, objects and {", ".join(OPTIONS)}')
    try:
        PlannerParams(**options).validate()
    except TypeError as exc:
        raise PlannerInputError(str(source), f'bad option: {exc}') from None
    return options


def read_catalogue(path: str | Path, hands: list[str] | None = None,
                   options: dict[str, Any] | None = None) -> Catalogue:
    """Read a catalogue from a YAML file or a folder of meshes (module doc).

    ``hands`` and ``options`` (e.g. from the command line) replace the file's values
    when given; a folder takes its hands from ``hands`` (default: sah_right).
    Raises PlannerInputError naming the file and the bad entry.
    """
    source = Path(path).expanduser()
    if source.is_dir():
        meshes = sorted(p for p in source.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
        if not meshes:
            raise PlannerInputError(str(source), f'no mesh files ({", ".join(MESH_SUFFIXES)})')
        doc: dict[str, Any] = {'hands': hands or ['sah_right'],
                               'objects': [{'id': p.stem, 'mesh': str(p)} for p in meshes]}
    elif source.is_file():
        try:
            doc = yaml.safe_load(source.read_text())
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            raise PlannerInputError(str(source), f'not valid YAML: {exc}') from None
        if not isinstance(doc, dict):
            raise PlannerInputError(str(source), 'expected a mapping with hands and objects')
    else:
        raise PlannerInputError(str(source), 'catalogue not found (a YAML file or a folder '
                                'of meshes)')
    if hands:
        doc['hands'] = hands
    doc.update(options or {})
    base = source if source.is_dir() else source.parent
    hand_list = doc.get('hands', ['sah_right'])
    if isinstance(hand_list, str) or not isinstance(hand_list, list) or not hand_list:
        raise PlannerInputError(_where(source, 'hands'), f'expected a list, got {hand_list!r}')
    items = doc.get('objects')
    if not isinstance(items, list) or not items:
        raise PlannerInputError(_where(source, 'objects'), 'expected a non-empty list')
    objects = [_object(item, base, source, i) for i, item in enumerate(items)]
    seen: set[str] = set()
    for o in objects:
        if o.id in seen:
            raise PlannerInputError(_where(source, 'objects'), f'id {o.id!r} appears twice')
        seen.add(o.id)
    return Catalogue([_hand(h, base, source) for h in hand_list], objects,
                     _options(doc, source))
