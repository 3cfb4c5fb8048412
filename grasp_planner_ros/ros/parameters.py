"""The node's parameters: declared with descriptors, validated, turned into a catalogue.

``PARAMETERS`` holds name, default and description of each; per catalogued object,
``objects.<id>.mesh`` / ``.scale`` / ``.frame_id`` are declared once ``object_ids`` is
known. ``read_configuration`` checks them with the planner's own rules and loads the
hand and every mesh, so that a bad value stops the node at start with its name.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..core.errors import PlannerInputError
from ..core.hand import HandModel, load_hand
from ..core.object_model import MAX_FACES, MAX_MESH_BYTES, load_mesh
from ..core.planner import PlannerParams
from ..core.resources import resolve_object

PARAMETERS: list[tuple[str, object, str]] = [
    ('hand_description', 'sah_right', 'hand description YAML or shipped hand name'),
    ('object_ids', ['mug'], 'ids of the catalogued objects'),
    ('positions', 60, 'grasp-frame positions per object'),
    ('orientations', 60, 'grasp-frame orientations per object'),
    ('friction', 0.5, 'friction coefficient of the force-closure test (<= 0.5)'),
    ('contact_model', 'reach', "finger workspace model of the contact search: 'reach' "
     "(the reach map) or the paper's sphere sets ('spheres')"),
    ('workers', 1, 'processes per computation'),
    ('cache_dir', '~/.cache/grasp_planner_ros', 'grasp list cache folder'),
    ('precompute_at_start', True, 'load or compute every list at start'),
    ('max_compute_seconds', 30.0, 'longest computation a service call may run; '
     '0: the service only serves cached lists'),
    ('record_path', '', 'MCAP file to record to; empty: no recording'),
    ('marker_count', 5, 'grasps shown on ~/grasp_markers'),
    ('arm_description', 'arm6', 'arm YAML or shipped arm for select_grasps use_arm'),
    ('max_frames', 200_000, 'limit: grasp frames (positions x orientations) of one '
     'computation'),
    ('max_grasps_per_response', 10_000, 'limit: max_count of a request'),
    ('max_concurrent_computations', 1, 'limit: computations running at once; more '
     'are refused'),
    ('max_action_seconds', 1800.0, 'limit: longest compute_grasps goal; 0: none'),
    ('max_mesh_faces', MAX_FACES, 'limit: triangles of a catalogued mesh'),
    ('max_mesh_bytes', MAX_MESH_BYTES, 'limit: size of a catalogued mesh file'),
    ('ranking', 'robust', "grasp ranking: 'robust' (curvature weighted by the force a 1 N "
     "load needs) or the paper's curvature ranking ('paper')"),
    ('physics_top', 0, 'best grasps of each computed list to replay in MuJoCo (0: none)'),
]


def descriptor(text: str) -> ParameterDescriptor:
    """Return a parameter descriptor with its description."""
    return ParameterDescriptor(description=text)


class ConfigError(Exception):
    """A parameter is invalid: the message names it."""


@dataclass(frozen=True)
class CatalogueEntry:
    """An object the node serves: mesh path, scale to metres, frame id of its poses."""

    mesh: Path
    scale: float
    frame_id: str


def declare(node: Node) -> None:
    """Declare every parameter on ``node``, with the per-object ones for its object_ids."""
    for name, value, text in PARAMETERS:
        node.declare_parameter(name, value, descriptor(text))
    ids = node.get_parameter('object_ids').value
    for object_id in ids:
        node.declare_parameter(f'objects.{object_id}.mesh', Parameter.Type.STRING,
                               descriptor('mesh file (relative: also looked up '
                                          'among the shipped objects)'))
        node.declare_parameter(f'objects.{object_id}.scale', 1.0,
                               descriptor('factor from mesh units to metres'))
        node.declare_parameter(f'objects.{object_id}.frame_id', object_id,
                               descriptor('frame id of the object (poses are in it)'))


def frames_problem(params: PlannerParams, max_frames: int) -> str:
    """Why a computation of ``params`` is over the max_frames limit ('' if it is not)."""
    frames = params.positions * params.orientations
    if frames <= max_frames:
        return ''
    return (f'{params.positions} positions x {params.orientations} orientations = {frames} '
            f'frames, over the max_frames limit ({max_frames})')


def read_configuration(get: Callable[[str], Any]
                       ) -> tuple[HandModel, dict[str, CatalogueEntry], PlannerParams]:
    """Validate the parameters (``get``: name -> value) and load the hand and catalogue.

    Raises ConfigError naming the first bad parameter (the node exits 2 with it).
    """
    try:
        hand = load_hand(get('hand_description'))
    except PlannerInputError as exc:
        raise ConfigError(f'parameter hand_description: {exc}') from None
    for name in ('positions', 'orientations', 'workers', 'marker_count', 'max_frames',
                 'max_grasps_per_response', 'max_concurrent_computations',
                 'max_mesh_faces', 'max_mesh_bytes'):
        if int(get(name)) <= 0:
            raise ConfigError(f'parameter {name}: must be positive, got {get(name)}')
    for name in ('max_compute_seconds', 'max_action_seconds'):
        value = float(get(name))
        if not math.isfinite(value) or value < 0:
            raise ConfigError(f'parameter {name}: must be a finite number >= 0, got '
                              f'{value}')
    params = PlannerParams(positions=int(get('positions')),
                           orientations=int(get('orientations')),
                           friction=float(get('friction')),
                           contact_model=str(get('contact_model')),
                           ranking=str(get('ranking')),
                           physics_top=int(get('physics_top')))
    try:
        params.validate()
    except PlannerInputError as exc:
        raise ConfigError(f'parameter {exc}') from None
    problem = frames_problem(params, int(get('max_frames')))
    if problem:
        raise ConfigError(f'parameters positions, orientations: {problem}')
    catalogue = {}
    ids = get('object_ids')
    if not ids:
        raise ConfigError('parameter object_ids: the catalogue is empty')
    for object_id in ids:
        if not object_id or '/' in object_id or object_id.startswith('.'):
            raise ConfigError(f'parameter object_ids: invalid id {object_id!r}')
        mesh = get(f'objects.{object_id}.mesh')
        if mesh is None:
            raise ConfigError(f'parameter objects.{object_id}.mesh: not set')
        path = resolve_object(mesh)
        scale = float(get(f'objects.{object_id}.scale'))
        try:
            load_mesh(path, scale, int(get('max_mesh_faces')),
                      int(get('max_mesh_bytes')))
        except PlannerInputError as exc:
            raise ConfigError(f'parameter objects.{object_id}.mesh: {exc}') from None
        catalogue[object_id] = CatalogueEntry(path.resolve(), scale,
                                              get(f'objects.{object_id}.frame_id'))
    return hand, catalogue, params
