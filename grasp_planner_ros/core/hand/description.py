"""The hand description: a small YAML file a user writes for a new hand.

It names the URDF (or xacro file, with ``urdf_args``), the root (palm) link, each
finger (its actuated joints, abduction joint, fingertip link, and optionally the
fingertip sphere: ``tip_radius`` in metres, ``tip_centre`` in the tip link frame;
otherwise it is taken from the tip link's collision geometry, see fingertip.py),
which finger is the thumb, the rest and open configurations, the joints held fixed
during planning, optionally each flexion joint's closing sign (``closing``:
joint -> 1 or -1; inferred from the kinematics when absent) and ``joint_margin``, the
fraction of each finger joint's range the planner keeps free at both ends (0 unless
given; a planner parameter overrides it). Angles of revolute
joints are in radians unless ``angle_unit: degree``; prismatic joints are always in
metres. See docs/bring_your_hand.md.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..base.errors import PlannerInputError
from .urdf_source import resolve_uri


@dataclass(frozen=True)
class FingerDescription:
    """One finger: actuated joints (first may be abduction), tip link and radius (m)."""

    name: str
    joints: tuple[str, ...]
    abduction_joint: str | None
    tip_link: str
    tip_radius: float | None = None
    tip_centre: tuple[float, float, float] | None = None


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
    urdf_args: dict[str, str] = field(default_factory=dict)
    closing: dict[str, int] = field(default_factory=dict)
    angle_scale: float = 1.0
    joint_margin: float = 0.0
    mimic: dict[str, tuple[str, float, float]] = field(default_factory=dict)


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


# libyaml's safe loader where PyYAML was built with it: the pure-Python one takes 17 ms
# of every plan command on a hand description.
_SAFE_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


def load_hand_description(path: str | Path) -> HandDescription:
    """Read and validate a hand description YAML (structure only, not the URDF)."""
    path = Path(path).expanduser().resolve()
    where = str(path)
    try:
        data = yaml.load(path.read_text(), Loader=_SAFE_LOADER)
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
        radius = None
        if 'tip_radius' in item:
            radius = float(_need(item, 'tip_radius', (int, float), fwhere))
            if not math.isfinite(radius) or radius <= 0:
                raise PlannerInputError(fwhere, f'tip_radius must be positive, got {radius}')
        centre = item.get('tip_centre')
        if centre is not None:
            if not isinstance(centre, list) or len(centre) != 3 or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool)
                    and math.isfinite(v) and abs(v) < 1.0 for v in centre):
                raise PlannerInputError(fwhere, 'tip_centre must be three finite numbers '
                                        f'(m, tip link frame, each under 1 m), got {centre!r}')
            if radius is None:
                raise PlannerInputError(fwhere, 'tip_centre needs tip_radius too')
            centre = tuple(float(v) for v in centre)
        abd = item.get('abduction_joint')
        if abd is not None and abd not in joints:
            raise PlannerInputError(fwhere, f'abduction_joint {abd!r} is not in its joints')
        fingers.append(FingerDescription(str(_need(item, 'name', str, fwhere)), joints,
                                         abd, str(_need(item, 'tip_link', str, fwhere)),
                                         radius, centre))
    names = [f.name for f in fingers]
    if len(set(names)) != len(names):
        raise PlannerInputError(where, f'finger names must be unique, got {names}')
    if len(fingers) < 3:
        raise PlannerInputError(where, 'a precision grasp needs at least three fingers')
    thumb = _need(data, 'thumb', str, where)
    if thumb not in names:
        raise PlannerInputError(where, f'thumb {thumb!r} is not one of the fingers {names}')
    urdf = resolve_uri(os.path.expanduser(_need(data, 'urdf', str, where)), path,
                       'the hand URDF')
    args = data.get('urdf_args', {}) or {}
    if not isinstance(args, dict):
        raise PlannerInputError(where, "'urdf_args' must map xacro argument names to values")
    closing = data.get('closing', {}) or {}
    if not isinstance(closing, dict) or any(v not in (1, -1) or isinstance(v, bool)
                                            for v in closing.values()):
        raise PlannerInputError(where, "'closing' must map joint names to 1 or -1, got "
                                f'{closing!r}')
    margin = data.get('joint_margin', 0.0)
    if not isinstance(margin, (int, float)) or isinstance(margin, bool) \
            or not 0 <= margin < 0.5:
        raise PlannerInputError(where, f"'joint_margin' must be a number in [0, 0.5), got "
                                f'{margin!r}')
    mimic = _mimic(data.get('mimic', {}) or {}, where)
    return HandDescription(path, str(_need(data, 'name', str, where)), urdf,
                           str(_need(data, 'root_link', str, where)), tuple(fingers), thumb,
                           _angles(data, 'rest', 1.0, where),
                           _angles(data, 'open', 1.0, where),
                           _angles(data, 'fixed_joints', 1.0, where),
                           {str(k): str(v) for k, v in args.items()},
                           {str(k): int(v) for k, v in closing.items()}, scale,
                           float(margin), mimic)


def _mimic(data: Any, where: str) -> dict[str, tuple[str, float, float]]:
    """Parse ``mimic``: joint -> {joint: leader, multiplier: 1, offset: 0} (rad per rad)."""
    if not isinstance(data, dict):
        raise PlannerInputError(where, "'mimic' must map joint names to {joint, multiplier, "
                                'offset}')
    out = {}
    for name, item in data.items():
        if not isinstance(item, dict) or not isinstance(item.get('joint'), str) or \
                set(item) - {'joint', 'multiplier', 'offset'}:
            raise PlannerInputError(where, f'mimic {name!r} must be {{joint: <leader>, '
                                    f'multiplier: <number>, offset: <number>}}, got {item!r}')
        numbers = [item.get('multiplier', 1.0), item.get('offset', 0.0)]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                   and math.isfinite(v) for v in numbers):
            raise PlannerInputError(where, f'mimic {name!r}: multiplier and offset must be '
                                    f'finite numbers, got {numbers}')
        out[str(name)] = (item['joint'], float(numbers[0]), float(numbers[1]))
    return out
