"""The select command: the best listed grasps valid in a scene (paper 3.7), with an arm or not."""
from __future__ import annotations

import argparse
from pathlib import Path

from .arguments import DEFAULT_CACHE, Command, list_parts, output_path, positive_float, \
    positive_int


def add_parsers(sub: argparse._SubParsersAction) -> dict[str, Command]:
    """Add select to ``sub``; return its function."""
    sel = sub.add_parser('select', help='best grasps valid in a scene (world frame)')
    sel.add_argument('list', help='grasp list JSON')
    sel.add_argument('--object-pose', nargs=7, type=float, default=[0, 0, 0, 0, 0, 0, 1],
                     metavar=('X', 'Y', 'Z', 'QX', 'QY', 'QZ', 'QW'),
                     help='object pose in the world (m, quaternion x y z w)')
    sel.add_argument('--plane', nargs=4, type=float, metavar=('NX', 'NY', 'NZ', 'D'),
                     help='support plane n.x = d; the solid is below it (n.x <= d)')
    sel.add_argument('--obstacles', help='obstacle YAML (boxes, cylinders, spheres, meshes)')
    sel.add_argument('--approach', type=positive_float, default=0.10,
                     help='pre-grasp retreat distance (m, default 0.1)')
    sel.add_argument('--max', type=positive_int, default=10, help='grasps to return')
    sel.add_argument('--arm', help="arm description YAML or shipped arm ('arm6')")
    sel.add_argument('--base', nargs=4, type=float, metavar=('X', 'Y', 'Z', 'YAW'),
                     help='fixed arm base pose (m, rad); default: sampled in a ring')
    sel.add_argument('--base-ring', nargs=3, type=float, default=[0.3, 0.9, 30],
                     metavar=('RMIN', 'RMAX', 'N'),
                     help='ring of base positions around the object (default 0.3 0.9 30)')
    sel.add_argument('--cloud', help="a depth camera's view of the scene in the world frame "
                     '(PLY, PCD or .npy, m): its points away from the object and the plane '
                     'are obstacles')
    sel.add_argument('--cloud-clearance', type=positive_float, default=0.005,
                     help='m the hand keeps from the cloud\'s obstacle points (default 0.005)')
    sel.add_argument('--cloud-margin', type=positive_float, default=0.01,
                     help="m from the object's mesh within which a cloud point is the "
                     "object's own (default 0.01)")
    sel.add_argument('--check-picks', type=positive_int, metavar='N',
                     help='execute up to N of the valid grasps in a MuJoCo pick with the '
                     'object alone on --plane (0.2 kg, lift 10 cm, hold 2 s) and answer '
                     'those that pick (at most --max); needs --plane and the list\'s mesh')
    sel.add_argument('--cache-dir', default=str(DEFAULT_CACHE),
                     help='cache of convex parts and pick scenes (--check-picks)')
    sel.add_argument('--json', metavar='OUT', help='write the selection to this JSON file: '
                     'each grasp\'s palm pose, postures to execute, approach, arm')
    return {'select': select_command}


def select_command(args: argparse.Namespace) -> int:
    """Print the best listed grasps valid in the scene the arguments describe."""
    if args.json:
        output_path(args.json, '.json')
    import json

    from scipy.spatial.transform import Rotation

    from ..core.base.errors import PlannerInputError
    from ..core.base.point_files import read_points
    from ..core.lists.grasp_list import atomic_write_text
    from ..core.search.planner import hand_grasp_centre
    from ..core.selection.environment import Environment, Obstacle, pose_matrix
    from ..core.selection.selector import GraspSelector

    grasp_list, hand, mesh = list_parts(args.list)
    if args.check_picks and not args.plane:
        raise PlannerInputError('--check-picks', 'needs --plane: the pick is tried from it')
    env = Environment.from_yaml(args.obstacles) if args.obstacles else Environment([])
    if args.plane:
        env = Environment(env.obstacles + [Obstacle('plane', tuple(args.plane))])
    pose = pose_matrix(args.object_pose[:3], args.object_pose[3:], '--object-pose')
    selector = GraspSelector(hand, grasp_list, hand_grasp_centre(hand), args.approach,
                             object_mesh=mesh)
    arm, bases = None, None
    if args.arm:
        from ..core.selection.arm import ArmModel, ring_bases
        arm = ArmModel(args.arm)
        if args.base:
            bases = [pose_matrix(args.base[:3], Rotation.from_euler('z', args.base[3])
                                 .as_quat(), '--base')]
        else:
            r_min, r_max, count = args.base_ring
            bases = ring_bases(pose[:3, 3], r_min, r_max, int(count))
    if args.cloud:
        env.cloud = selector.scene_cloud(read_points(args.cloud), args.cloud_clearance, pose,
                                         env, args.cloud_margin, whole=arm is not None)
    if args.check_picks:
        from ..core.picking.pick_check import PickChecker
        checker = PickChecker(hand, mesh, selector.axis, selector.distance,
                              Path(args.cache_dir))
        result, _ = checker.check(selector.select(pose, env, max(args.check_picks, args.max),
                                                  arm, bases), pose, env, args.max)
    else:
        result = selector.select(pose, env, args.max, arm, bases)
    if args.json:
        doc = result.to_dict(list(arm.model.names)[1:] if arm is not None else None)
        atomic_write_text(args.json, json.dumps(doc, indent=1) + '\n')
    print(result.summary(len(grasp_list.grasps)))
    print(f"{'rank':>4} {'quality':>7}  palm position (world, m)   orientation (x y z w)"
          "   pre-grasp opening" + ('   pick' if args.check_picks else ''))
    for s in result.grasps:
        q = Rotation.from_matrix(s.palm_pose[:3, :3]).as_quat()
        p = ' '.join(f'{v:+.3f}' for v in s.palm_pose[:3, 3])
        arm_text = ''
        if s.arm is not None:
            b = s.arm.base[:3, 3]
            arm_text = (f'   base {b[0]:+.2f} {b[1]:+.2f}  arm ' +
                        ' '.join(f'{v:+.2f}' for v in s.arm.q))
        print(f'{s.rank:>4} {s.grasp.quality:>7.3f}  {p}   '
              f'{" ".join(f"{v:+.3f}" for v in q)}   {s.opening:<12}{arm_text}'
              + ('   checked' if s.pick_checked else ''))
    if args.json:
        print(f'wrote {args.json}')
    return 0 if result.grasps else 1
