"""The hand description: a small YAML file a user writes for a new hand.

It names, in the URDF it points to, the root (palm) link, each finger (its
actuated joints, abduction joint, fingertip link whose origin is the fingertip
sphere centre, fingertip radius in metres), which finger is the thumb, the rest
and open configurations and the joints held fixed during planning. Angles are
in radians unless ``angle_unit: degree``. See the README, "Adding a hand".
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .errors import PlannerInputError


@dataclass(frozen=True)
class FingerDescription:
    """One finger: actuated joints (first may be abduction), tip link and radius (m)."""

    name: str
    joints: tuple[str, ...]
    abduction_joint: str | None
    tip_link: str
    tip_radius: float


@dataclass(frozen=True)
class HandDescription:
    """A validated hand description; joint values in radians."""

    path: Path
    name: str
    urdf: Path
    root_link: str
    fingers: tuple[FingerDescription, ...]
    thumb: str
    rest: dict[str, float]
    open: dict[str, float]
    fixed_joints: dict[str, float]


def _need(data: dict, key: str, kind: type | tuple, where: str) -> Any:
    if key not in data:
        raise PlannerInputError(where, f'missing required key {key!r}')
    value = data[key]
    if not isinstance(value, kind) or isinstance(value, bool):
        raise PlannerInputError(where, f'{key!r} must be {_kind_name(kind)}, got {value!r}')
    return value


def _kind_name(kind: type | tuple) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return ' or '.join({str: 'a string', list: 'a list', dict: 'a mapping',
                        float: 'a number', int: 'a number'}[k] for k in kinds)


def _angles(data: dict, key: str, scale: float, where: str) -> dict[str, float]:
    values = data.get(key, {}) or {}
    if not isinstance(values, dict):
        raise PlannerInputError(where, f'{key!r} must map joint names to angles')
    out = {}
    for joint, value in values.items():
        if not isinstance(value, (int, float)) or isinstance(value, bool) \
                or not math.isfinite(value):
            raise PlannerInputError(where, f'{key}.{joint} must be a finite number')
        out[str(joint)] = float(value) * scale
    return out


def load_hand_description(path: str | Path) -> HandDescription:
    """Read and validate a hand description YAML (structure only, not the URDF)."""
    path = Path(path).expanduser().resolve()
    where = str(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise PlannerInputError(where, f'cannot read hand description: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise PlannerInputError(where, f'malformed YAML: {exc}'.replace('\n', ' ')) from None
    if not isinstance(data, dict):
        raise PlannerInputError(where, 'a hand description must be a YAML mapping')
    unit = data.get('angle_unit', 'radian')
    if unit not in ('radian', 'degree'):
        raise PlannerInputError(where, f"angle_unit must be 'radian' or 'degree', got {unit!r}")
    scale = math.pi / 180.0 if unit == 'degree' else 1.0
    fingers = []
    for i, item in enumerate(_need(data, 'fingers', list, where)):
        fwhere = f'{where}: fingers[{i}]'
        if not isinstance(item, dict):
            raise PlannerInputError(fwhere, 'each finger must be a mapping')
        joints = tuple(str(j) for j in _need(item, 'joints', list, fwhere))
        if not joints:
            raise PlannerInputError(fwhere, 'a finger needs at least one actuated joint')
        radius = float(_need(item, 'tip_radius', (int, float), fwhere))
        if not math.isfinite(radius) or radius <= 0:
            raise PlannerInputError(fwhere, f'tip_radius must be positive, got {radius}')
        abd = item.get('abduction_joint')
        if abd is not None and abd not in joints:
            raise PlannerInputError(fwhere, f'abduction_joint {abd!r} is not in its joints')
        fingers.append(FingerDescription(str(_need(item, 'name', str, fwhere)), joints,
                                         abd, str(_need(item, 'tip_link', str, fwhere)),
                                         radius))
    names = [f.name for f in fingers]
    if len(set(names)) != len(names):
        raise PlannerInputError(where, f'finger names must be unique, got {names}')
    if len(fingers) < 3:
        raise PlannerInputError(where, 'a precision grasp needs at least three fingers')
    thumb = _need(data, 'thumb', str, where)
    if thumb not in names:
        raise PlannerInputError(where, f'thumb {thumb!r} is not one of the fingers {names}')
    urdf = Path(_need(data, 'urdf', str, where)).expanduser()
    urdf = (path.parent / urdf).resolve() if not urdf.is_absolute() else urdf
    return HandDescription(path, str(_need(data, 'name', str, where)), urdf,
                           str(_need(data, 'root_link', str, where)), tuple(fingers), thumb,
                           _angles(data, 'rest', scale, where),
                           _angles(data, 'open', scale, where),
                           _angles(data, 'fixed_joints', scale, where))
