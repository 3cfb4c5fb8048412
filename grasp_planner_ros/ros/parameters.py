"""The node's parameters: name, default and description, declared with descriptors.

Per catalogued object, ``objects.<id>.mesh`` / ``.scale`` / ``.frame_id`` are declared
by the node once ``object_ids`` is known.
"""
from __future__ import annotations

from rcl_interfaces.msg import ParameterDescriptor

from ..core.object_model import MAX_FACES, MAX_MESH_BYTES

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
