"""The grasp list file: the contract other tools read (docs/grasp_list_format.md).

JSON, ``format: grasp_planner_ros/grasp_list``, ``version: 3`` (versions 1, without the
executable postures, and 2, without each contact's ``link``, are still read). Units:
metres; positions and vectors in the object mesh frame after scaling; ``palm_pose`` is
the hand root link pose in that frame;
quaternions (x, y, z, w); joint values in radians for every non-fixed URDF joint, mimic
joints included, in ``joint_names`` order (the pre-grasp and squeeze postures too).
Best grasp first.
"""
from __future__ import annotations

import copy
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..base.errors import PlannerInputError

FORMAT = 'grasp_planner_ros/grasp_list'
VERSION = 3
READ_VERSIONS = (1, 2, 3)
PALM_FINGER = 'palm'  # the ``finger`` of a power grasp's palm contact
_UMASK = os.umask(0o022)
os.umask(_UMASK)  # read once, at import, while nothing else runs
_FILE_MODE = 0o666 & ~_UMASK


@dataclass
class Contact:
    """A contact: finger name, point and outward unit normal (object frame), the link touching.

    ``link``: the hand link whose collision geometry touches the object there (the
    finger's pad link for a fingertip contact, any phalanx for a sweep contact); empty
    when read from a list of version 1 or 2, which had fingertip contacts only.
    """

    finger: str
    position: list[float]
    normal: list[float]
    curvature_score: float
    link: str = ''


@dataclass
class Grasp:
    """One grasp: rank (0 = best), palm pose, joint state, contacts, quality."""

    rank: int
    palm_pose: dict[str, list[float]]
    joint_names: list[str]
    joint_positions: list[float]
    contacts: list[Contact]
    quality: float
    physics: dict[str, Any] | None = None  # physics validation result (physics/protocol.py) if run
    pre_grasp_positions: list[float] | None = None  # fingers opened (postures.py)
    squeeze_positions: list[float] | None = None    # targets past contact (postures.py)
    approach: dict[str, Any] | None = None  # direction (unit, object frame), distance,
    #                                         min_distance (m): the palm's straight approach
    peak_force: float | None = None  # N per N of load (stability.peak_contact_force)

    @property
    def palm_touches(self) -> bool:
        """Whether the palm is one of the contacts (a power grasp)."""
        return any(c.finger == PALM_FINGER for c in self.contacts)

    def to_dict(self) -> dict[str, Any]:
        """Return the grasp's JSON object: what ``asdict`` gives, at a tenth of its cost."""
        return {
            'rank': self.rank,
            'palm_pose': {k: list(v) for k, v in self.palm_pose.items()},
            'joint_names': list(self.joint_names),
            'joint_positions': list(self.joint_positions),
            'contacts': [{'finger': c.finger, 'position': list(c.position),
                          'normal': list(c.normal), 'curvature_score': c.curvature_score,
                          'link': c.link} for c in self.contacts],
            'quality': self.quality,
            'physics': copy.deepcopy(self.physics),
            'pre_grasp_positions': _copied(self.pre_grasp_positions),
            'squeeze_positions': _copied(self.squeeze_positions),
            'approach': copy.deepcopy(self.approach),
            'peak_force': self.peak_force,
        }


def _copied(values: list[float] | None) -> list[float] | None:
    return None if values is None else list(values)


@dataclass
class GraspList:
    """A full grasp list with the hand, object and planning statistics."""

    hand: dict[str, Any]
    object: dict[str, Any]
    friction_coefficient: float
    grasps: list[Grasp] = field(default_factory=list)
    stats: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON document (format and version first; a copy of the list's data)."""
        return {'format': FORMAT, 'version': VERSION, 'hand': copy.deepcopy(self.hand),
                'object': copy.deepcopy(self.object),
                'friction_coefficient': self.friction_coefficient,
                'grasps': [g.to_dict() for g in self.grasps], 'stats': copy.deepcopy(self.stats)}


def _finite_list(value: Any, n: int, where: str) -> list[float]:
    if not isinstance(value, list) or len(value) != n or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value):
        raise PlannerInputError(where, f'expected a list of {n} finite numbers')
    return [float(v) for v in value]


def from_dict(doc: Any, where: str = 'grasp list') -> GraspList:
    """Validate a parsed document and build a GraspList (PlannerInputError if invalid)."""
    if not isinstance(doc, dict) or doc.get('format') != FORMAT:
        raise PlannerInputError(where, f'not a grasp list (format is not {FORMAT!r})')
    if doc.get('version') not in READ_VERSIONS:
        raise PlannerInputError(where, f'unsupported grasp list version {doc.get("version")!r}'
                                f' (this reader supports {READ_VERSIONS})')
    try:
        grasps = []
        for i, g in enumerate(doc['grasps']):
            gw = f'{where}: grasps[{i}]'
            pose = g['palm_pose']
            _finite_list(pose['position'], 3, gw + '.palm_pose.position')
            _finite_list(pose['orientation'], 4, gw + '.palm_pose.orientation')
            names = [str(n) for n in g['joint_names']]
            _finite_list(g['joint_positions'], len(names), gw + '.joint_positions')
            contacts = [Contact(str(c['finger']), _finite_list(c['position'], 3, gw),
                                _finite_list(c['normal'], 3, gw), float(c['curvature_score']),
                                str(c.get('link', '')))
                        for c in g['contacts']]
            physics = g.get('physics')
            if physics is not None and not isinstance(physics, dict):
                raise PlannerInputError(gw, 'physics must be a mapping')
            postures = [None if g.get(k) is None else
                        _finite_list(g[k], len(names), f'{gw}.{k}')
                        for k in ('pre_grasp_positions', 'squeeze_positions')]
            approach = g.get('approach')
            if approach is not None:
                approach = {'direction': _finite_list(approach['direction'], 3,
                                                      gw + '.approach.direction'),
                            'distance': float(approach['distance']),
                            'min_distance': float(approach['min_distance'])}
            peak = g.get('peak_force')
            grasps.append(Grasp(int(g['rank']), {k: list(map(float, v)) for k, v in pose.items()},
                                names, [float(v) for v in g['joint_positions']], contacts,
                                float(g['quality']), physics, *postures, approach,
                                None if peak is None else float(peak)))
        return GraspList(dict(doc['hand']), dict(doc['object']),
                         float(doc['friction_coefficient']), grasps, dict(doc.get('stats', {})))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise PlannerInputError(where, f'malformed grasp list: {type(exc).__name__}: {exc}'
                                ) from None


def read_grasp_list(path: str | Path) -> GraspList:
    """Read and validate a grasp list file."""
    where = str(path)
    try:
        doc = json.loads(Path(path).read_text())
    except OSError as exc:
        raise PlannerInputError(where, f'cannot read grasp list: {exc.strerror}') from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise PlannerInputError(where, f'not valid JSON: {exc}') from None
    return from_dict(doc, where)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically.

    Readers see the old file or the whole new one: a temporary file in the same
    folder, fsync, then rename over the target.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f'.{path.name}.', suffix='.tmp')
    try:
        os.fchmod(fd, _FILE_MODE)  # mkstemp makes 0600; a written file reads as usual
        with os.fdopen(fd, 'wb') as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see atomic_write_bytes)."""
    atomic_write_bytes(path, text.encode())


def dumps(doc: dict[str, Any]) -> str:
    """Return a grasp list document as JSON text: one line per top-level key and per grasp.

    Readable and diffable, and written by json's C encoder (``indent`` would make it use
    the pure-Python one: 85 ms instead of 10 for the horse's list).
    """
    parts = []
    for key, value in doc.items():
        if key == 'grasps' and value:
            rows = ',\n  '.join(json.dumps(g) for g in value)
            parts.append(f' "grasps": [\n  {rows}\n ]')
        else:
            parts.append(f' {json.dumps(key)}: {json.dumps(value)}')
    return '{\n' + ',\n'.join(parts) + '\n}\n'


def write_grasp_list(grasp_list: GraspList, path: str | Path) -> None:
    """Write the list atomically as JSON (``dumps``)."""
    atomic_write_text(path, dumps(grasp_list.to_dict()))
