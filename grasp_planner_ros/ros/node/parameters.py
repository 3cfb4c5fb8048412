"""The node's parameters: declared with descriptors, validated, turned into a catalogue.

``PARAMETERS`` holds each parameter's name, default, description, range and whether it
may change at run time. Ranges go into the descriptors (rclpy refuses a value outside
them, at start and in set_parameters); per catalogued object, ``objects.<id>.mesh`` /
``.scale`` / ``.frame_id`` are declared read-only once ``object_ids`` is known.
``read_configuration`` checks every value with the planner's own rules and loads the
hand and every mesh, so that a bad value stops the node at start with its name;
``check_change`` applies the same rules to a set_parameters request.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterUninitializedException)
from rclpy.node import Node
from rclpy.parameter import Parameter

from ...batch.index import INDEX, is_done, read_index
from ...core.base.errors import PlannerInputError
from ...core.base.options import (MAX_PICK_CHECKS, MAX_SQUEEZE_FORCE, MAX_SUPPORTS,
                                  MAX_TABLE_PRESS, SQUEEZE_FORCE)
from ...core.base.resources import resolve_object
from ...core.hand.model import HandModel, load_hand
from ...core.objects.model import MAX_FACES, MAX_MESH_BYTES, load_mesh
from ...core.search.planner import PlannerParams


@dataclass(frozen=True)
class Spec:
    """One parameter: default, description, range (ints and floats), read-only."""

    default: object
    text: str
    low: float | None = None
    high: float | None = None
    read_only: bool = False


RO = {'read_only': True}
PARAMETERS: dict[str, Spec] = {
    'hand_description': Spec('sah_right', 'hand description YAML or shipped hand name', **RO),
    'object_ids': Spec(['mug'], 'ids of the catalogued objects', **RO),
    'catalogue_dir': Spec('', "output folder of 'grasp-planner batch': its lists for this "
                          'hand are served too, with the options they were made with', **RO),
    'positions': Spec(60, 'grasp-frame positions per object', 1, 1_000_000),
    'orientations': Spec(60, 'grasp-frame orientations per object', 1, 1_000_000),
    'friction': Spec(0.5, 'friction coefficient of the force-closure test, in (0, 0.5]',
                     0.0, 0.5),
    'contact_model': Spec('reach', "finger workspace model of the contact search: 'reach' "
                          "(the reach map) or the paper's sphere sets ('spheres')"),
    'contacts': Spec('auto', "where fingers touch: 'auto' (fingers with one or two motors "
                     "close until they touch, on any phalanx; the others' tips by IK), 'tips' "
                     "(every tip by IK, the paper) or 'links' (every finger closes)"),
    'ranking': Spec('robust', "grasp ranking: 'robust' (curvature weighted by the force a "
                    "1 N load needs) or the paper's curvature ranking ('paper')"),
    'physics_top': Spec(0, 'best grasps of each computed list to replay in MuJoCo (0: none)',
                        0, 100_000),
    'supports': Spec(0, "the object's most probable resting poses on a table to plan grasps "
                     "clear of the table for as well (0: the paper's free-floating list)",
                     0, MAX_SUPPORTS),
    'squeeze_force': Spec(SQUEEZE_FORCE, 'newtons per contact that the squeeze posture of '
                          'each grasp pushes with', 0.1, MAX_SQUEEZE_FORCE),
    'cloud_squeeze_force': Spec(SQUEEZE_FORCE, 'newtons per contact of the squeeze posture '
                                'of the lists planned for a compute_grasps object_cloud (their '
                                'contacts lie on a guessed surface: a gentler squeeze turns '
                                'the object less)', 0.1, MAX_SQUEEZE_FORCE),
    'cloud_first_positions': Spec(0, 'grasp-frame positions of a first, coarser list that a '
                                  'compute_grasps object_cloud goal plans and serves while '
                                  'its full list computes (0: the full list\'s)', 0, 1_000_000),
    'cloud_first_orientations': Spec(0, 'grasp-frame orientations of that first list (0: the '
                                     'full list\'s; no first list unless it has fewer frames)',
                                     0, 1_000_000),
    'pick_checks': Spec(0, 'with supports: per resting pose, grasps executed in a MuJoCo pick '
                        'from a table until this many lift the object; select_grasps answers '
                        'those first (0: none)', 0, MAX_PICK_CHECKS),
    'table_press': Spec(0.0, 'with supports: how far (m) below the table a fingertip may be '
                        'put in a grasp posture, pressing the table to pinch a low object '
                        '(0: every link clears the table)', 0.0, MAX_TABLE_PRESS),
    'workers': Spec(1, 'processes per computation', 1, 256),
    'job_processes': Spec(3, 'worker processes for the heavy jobs (computations, '
                          'selections, physics), started with the node and replaced when '
                          'one dies; the services answer from the node process meanwhile',
                          1, 64, read_only=True),
    'job_niceness': Spec(10, 'niceness of the job processes (0-19): on busy cores the '
                         "node's answers go first", 0, 19, read_only=True),
    'cache_dir': Spec('~/.cache/grasp_planner_ros', 'grasp list cache folder', **RO),
    'precompute_at_start': Spec(True, 'load or compute every list at start (in the '
                                'background: requests meanwhile get "computing, N % done")',
                                **RO),
    'max_compute_seconds': Spec(30.0, 'longest computation a service call may run; 0: the '
                                'services only serve cached lists', 0.0, 86_400.0),
    'max_action_seconds': Spec(1800.0, 'limit: longest compute_grasps goal; 0: none',
                               0.0, 604_800.0),
    'max_select_seconds': Spec(0.5, 'time budget of a select_grasps request without the '
                               'arm (s); when it runs out the answer holds the grasps found '
                               'so far', 0.01, 600.0),
    'max_select_arm_seconds': Spec(3.0, 'time budget of a select_grasps request with the '
                                   'arm (s)', 0.01, 600.0),
    'max_arm_selections': Spec(1, 'limit: select_grasps requests with the arm running at '
                               'once; more are refused at once (no queue)', 1, 64),
    'record_path': Spec('', 'MCAP file to record to (an existing file is kept: the next '
                        'free <stem>_<n>.mcap is used); empty: no recording', **RO),
    'marker_count': Spec(5, 'grasps shown on ~/grasp_markers', 0, 1000),
    'topic_grasp_count': Spec(100, 'best grasps carried by ~/grasp_poses and '
                              '~/grasp_joint_states (one JointState each; the depth of '
                              'that topic)', 1, 10_000, read_only=True),
    'arm_description': Spec('arm6', 'arm YAML or shipped arm for select_grasps use_arm', **RO),
    'max_frames': Spec(200_000, 'limit: grasp frames (positions x orientations) of one '
                       'computation', 1, 100_000_000),
    'max_grasps_per_response': Spec(10_000, 'limit: max_count of a request', 1, 1_000_000),
    'max_concurrent_computations': Spec(1, 'limit: computations running at once; more are '
                                        'refused', 1, 64),
    'max_mesh_faces': Spec(MAX_FACES, 'limit: triangles of a catalogued mesh', 1,
                           100_000_000, read_only=True),
    'max_mesh_bytes': Spec(MAX_MESH_BYTES, 'limit: size of a catalogued mesh file', 1,
                           2 ** 40, read_only=True),
    'max_request_triangles': Spec(100_000, 'limit: triangles of all meshes of one '
                                  'select_grasps request', 0, 10_000_000),
    'max_request_vertices': Spec(100_000, 'limit: vertices of all meshes of one '
                                 'select_grasps request', 0, 10_000_000),
    'max_obstacles': Spec(256, 'limit: primitives plus meshes of one select_grasps request',
                          0, 100_000),
    'max_distance': Spec(100.0, 'limit: largest coordinate (m) of any position, ring radius '
                         'or approach distance in a request', 0.01, 1.0e6),
    'max_cloud_points': Spec(1_000_000, 'limit: points (width x height) of a select_grasps '
                             'scene_cloud or a compute_grasps object_cloud', 0, 100_000_000),
    'cloud_clearance': Spec(0.005, 'distance (m) the hand keeps from the obstacle points of a '
                            'select_grasps scene_cloud when the request leaves it 0',
                            0.0005, 0.1),
    'cloud_object_margin': Spec(0.01, "distance (m) to the object's mesh within which a "
                                "scene_cloud point is the object's own, not an obstacle",
                                0.0, 0.1),
    'select_pick_checks': Spec(0, 'select_grasps with a support_plane: up to this many of '
                               'the valid grasps executed, in order, in a MuJoCo pick with the '
                               'object alone on that plane before the answer; those that do not '
                               'pick are left out (0: none; the budget counts them)', 0, 1000),
    'record_clouds': Spec(False, "record each select_grasps request's scene_cloud whole "
                          '(false: its point count and SHA-256 only)'),
}
# Planner parameters that a set_parameters request may change: the lists are then
# looked up (or computed in the background) under their new cache keys.
PLANNER_FIELDS = ('positions', 'orientations', 'friction', 'contact_model', 'contacts',
                  'ranking', 'physics_top', 'supports', 'squeeze_force', 'pick_checks',
                  'table_press')
ID_LIMIT = 256  # characters of an object id echoed into answers, topics and recordings


def short(text: str, limit: int = ID_LIMIT) -> str:
    """``text`` cut to ``limit`` characters (a note of the full length when cut)."""
    if len(text) <= limit:
        return text
    return f'{text[:limit]}... ({len(text)} characters)'


def descriptor(text: str, spec: Spec | None = None) -> ParameterDescriptor:
    """Return a parameter descriptor: description, range, read-only flag."""
    d = ParameterDescriptor(description=text, read_only=bool(spec and spec.read_only))
    if spec is not None and spec.low is not None:
        if isinstance(spec.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                         to_value=float(spec.high),
                                                         step=0.0)]
        else:
            d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high),
                                            step=1)]
    return d


class ConfigError(Exception):
    """A parameter is invalid: the message names it."""


@dataclass(frozen=True)
class CatalogueEntry:
    """An object the node serves: mesh path, scale to metres, frame id of its poses.

    From a batch folder (catalogue_dir): the planner parameters its list was made with
    (the node's own do not apply to it) and the list file.
    """

    mesh: Path
    scale: float
    frame_id: str
    params: PlannerParams | None = None
    list_file: Path | None = None


def declare(node: Node) -> None:
    """Declare every parameter on ``node``, with the per-object ones for its object_ids.

    Raises ConfigError naming a value outside its range or of the wrong type.
    """
    try:
        for name, spec in PARAMETERS.items():
            node.declare_parameter(name, spec.default, descriptor(spec.text, spec))
        for object_id in node.get_parameter('object_ids').value:
            ro = Spec(None, '', read_only=True)
            node.declare_parameter(f'objects.{object_id}.mesh', Parameter.Type.STRING,
                                   descriptor('mesh file (relative: also looked up among '
                                              'the shipped objects)', ro))
            node.declare_parameter(f'objects.{object_id}.scale', 1.0,
                                   descriptor('factor from mesh units to metres', ro))
            node.declare_parameter(f'objects.{object_id}.frame_id', object_id,
                                   descriptor('frame id of the object (poses are in it)', ro))
    except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
        # rclpy's text is '<what>: <name>'; say it the other way round, as elsewhere.
        what, _, name = str(exc).rpartition(': ')
        raise ConfigError(f'parameter {name}: {what}') from None


def getter(node: Node) -> Callable[[str], Any]:
    """Return a getter of ``node``'s parameters (name -> value; an unset one: None)."""
    def get(name: str) -> Any:
        try:
            return node.get_parameter(name).value
        except ParameterUninitializedException:
            return None
    return get


def frames_problem(params: PlannerParams, max_frames: int) -> str:
    """Why a computation of ``params`` is over the max_frames limit ('' if it is not)."""
    frames = params.positions * params.orientations
    if frames <= max_frames:
        return ''
    return (f'{params.positions} positions x {params.orientations} orientations = {frames} '
            f'frames, over the max_frames limit ({max_frames})')


def planner_params(get: Callable[[str], Any]) -> PlannerParams:
    """Return the PlannerParams of the parameters, validated (ConfigError names the bad one)."""
    params = PlannerParams(positions=int(get('positions')),
                           orientations=int(get('orientations')),
                           friction=float(get('friction')),
                           contact_model=str(get('contact_model')),
                           contacts=str(get('contacts')),
                           ranking=str(get('ranking')),
                           physics_top=int(get('physics_top')),
                           supports=int(get('supports')),
                           squeeze_force=float(get('squeeze_force')),
                           pick_checks=int(get('pick_checks')),
                           table_press=float(get('table_press')))
    try:
        params.validate()
    except PlannerInputError as exc:
        raise ConfigError(f'parameter {exc}') from None
    problem = frames_problem(params, int(get('max_frames')))
    if problem:
        raise ConfigError(f'parameters positions, orientations: {problem}')
    return params


def cloud_goal_params(params: PlannerParams, get: Callable[[str], Any]) -> PlannerParams:
    """Return the planner parameters of an object_cloud goal: ``params``, its own squeeze.

    ``get``: name -> value of the node's parameters (``cloud_squeeze_force``).
    """
    return replace(params, squeeze_force=float(get('cloud_squeeze_force')))


def cloud_first_params(params: PlannerParams, get: Callable[[str], Any]
                       ) -> PlannerParams | None:
    """Return the planner parameters of an object_cloud goal's first list, or None.

    ``params``: the goal's full list's; ``get``: name -> value of the node's parameters
    (``cloud_first_positions``, ``cloud_first_orientations``; 0: the full list's). None
    unless the first list has fewer frames. It skips the pick checks: it is there to be
    selectable soon.
    """
    positions = min(int(get('cloud_first_positions')) or params.positions, params.positions)
    orientations = min(int(get('cloud_first_orientations')) or params.orientations,
                       params.orientations)
    if positions * orientations >= params.positions * params.orientations:
        return None
    return replace(params, positions=positions, orientations=orientations, pick_checks=0)


def check_change(get: Callable[[str], Any], changes: dict[str, Any]) -> PlannerParams:
    """Validate a set_parameters request against the current values (``get``).

    Returns the planner parameters the change gives; raises ConfigError with the reason
    (read-only or unknown names, values the start-up checks would refuse).
    """
    for name in changes:
        spec = PARAMETERS.get(name)
        if spec is None or spec.read_only:
            raise ConfigError(f'parameter {name}: read-only (set it in the params file and '
                              'restart the node)')
    merged = {**{name: get(name) for name in PARAMETERS}, **changes}
    for name, value in changes.items():
        if isinstance(PARAMETERS[name].default, float) and not math.isfinite(float(value)):
            raise ConfigError(f'parameter {name}: must be finite, got {value}')
    return planner_params(merged.__getitem__)


def read_configuration(get: Callable[[str], Any]
                       ) -> tuple[HandModel, dict[str, CatalogueEntry], PlannerParams]:
    """Validate the parameters (``get``: name -> value) and load the hand and catalogue.

    Raises ConfigError naming the first bad parameter (the node exits 2 with it).
    """
    try:
        hand = load_hand(get('hand_description'))
    except PlannerInputError as exc:
        raise ConfigError(f'parameter hand_description: {exc}') from None
    params = planner_params(get)
    catalogue = {}
    ids = get('object_ids')
    folder = get('catalogue_dir')
    if not ids and not folder:
        raise ConfigError('parameter object_ids: the catalogue is empty')
    for object_id in ids:
        if not object_id or '/' in object_id or object_id.startswith('.') or \
                len(object_id) > ID_LIMIT:
            raise ConfigError(f'parameter object_ids: invalid id {short(object_id, 40)!r}')
        mesh = get(f'objects.{object_id}.mesh')
        if mesh is None:
            raise ConfigError(f'parameter objects.{object_id}.mesh: not set (is the params '
                              "file keyed '/**:' or by this node's full name?)")
        path = resolve_object(mesh)
        scale = float(get(f'objects.{object_id}.scale'))
        try:
            load_mesh(path, scale, int(get('max_mesh_faces')), int(get('max_mesh_bytes')))
        except PlannerInputError as exc:
            raise ConfigError(f'parameter objects.{object_id}.mesh: {exc}') from None
        catalogue[object_id] = CatalogueEntry(path.resolve(), scale,
                                              get(f'objects.{object_id}.frame_id'))
    if folder:
        catalogue.update(batch_catalogue(Path(folder).expanduser(), hand,
                                         int(get('max_mesh_bytes'))))
    return hand, catalogue, params


def batch_catalogue(folder: Path, hand: HandModel, max_bytes: int = MAX_MESH_BYTES
                    ) -> dict[str, CatalogueEntry]:
    """Return the objects of a batch output folder done for ``hand`` (same hand name).

    Frame id: the object id. Raises ConfigError for a folder without an index, with
    nothing for this hand, or naming an entry whose mesh or options are unusable (a
    missing mesh, one over ``max_bytes``). The meshes are not loaded here (a catalogue
    holds thousands): the face limit binds when a list must be computed.
    """
    entries = read_index(folder)
    if not entries:
        raise ConfigError(f'parameter catalogue_dir: {folder}: no {INDEX} (the output of '
                          "'grasp-planner batch')")
    found = {}
    for (_, object_id), entry in sorted(entries.items()):
        if entry.get('hand_name') != hand.name or not is_done(folder, entry):
            continue
        where = f'parameter catalogue_dir: {folder}: object {object_id!r}'
        try:
            params = PlannerParams(**entry.get('options', {}))
            params.validate()
            mesh = Path(entry['mesh'])
            if not mesh.is_file():
                raise PlannerInputError(str(mesh), 'mesh file not found')
            if mesh.stat().st_size > max_bytes:
                raise PlannerInputError(str(mesh), f'{mesh.stat().st_size} bytes, over the '
                                        f'max_mesh_bytes limit {max_bytes}')
        except (TypeError, KeyError, PlannerInputError) as exc:
            raise ConfigError(f'{where}: {exc}') from None
        found[object_id] = CatalogueEntry(mesh, float(entry.get('scale', 1.0)), object_id,
                                          params, folder / entry['list'])
    if not found:
        raise ConfigError(f'parameter catalogue_dir: {folder}: no list done for hand '
                          f'{hand.name!r}')
    return found


def with_planner(params: PlannerParams, positions: int = 0, orientations: int = 0
                 ) -> PlannerParams:
    """``params`` with other sampling counts (0: keep)."""
    return replace(params, positions=positions or params.positions,
                   orientations=orientations or params.orientations)
