"""``grasp-planner``: the command line over the planner API.

Commands: plan, batch (batch/command.py), validate, show, select, render, render-curvature,
render-workspace, hand, export, replay, recover.

User errors print one line ``grasp-planner: error: <thing>: <problem>`` and exit 2,
with no traceback and nothing written. The parser needs nothing heavy: each command
imports what it uses (numpy, scipy, trimesh, pinocchio, mujoco, ray, rclpy) when it
runs, so ``--help`` and argument errors answer at once.
"""
from __future__ import annotations

import argparse
import gc
import logging
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from .batch import command as batch_command
from .core.errors import PlannerInputError
from .core.grasp_list import read_grasp_list, write_grasp_list
from .core.options import CONTACT_MODELS, RANKINGS

if TYPE_CHECKING:
    from .core.grasp_list import GraspList

DEFAULT_CACHE = Path(os.environ.get('XDG_CACHE_HOME', Path.home() / '.cache')) / \
    'grasp_planner_ros'


def _int_at_least(minimum: int, wording: str):
    """Return an argparse type: an integer >= ``minimum``, else 'must be <wording>'."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'must be {wording}, got {text!r}') from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f'must be {wording}, got {value}')
        return value
    return parse


_positive_int = _int_at_least(1, 'a positive integer')
_non_negative_int = _int_at_least(0, 'an integer >= 0')


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text!r}') from None
    if not value > 0 or value == float('inf'):
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text}')
    return value


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='grasp-planner', description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)
    p = sub.add_parser('plan', help='compute (or load from the cache) a sorted grasp list')
    p.add_argument('--hand', required=True,
                   help="hand description YAML, or a shipped hand: 'sah_right', 'tri_finger'")
    p.add_argument('--object', required=True, help='object mesh (STL, OBJ, PLY, OFF, DAE, GLB)')
    p.add_argument('--scale', type=_positive_float, default=1.0,
                   help='factor from mesh units to metres (0.001 for millimetres)')
    p.add_argument('--positions', type=_positive_int, default=100,
                   help='grasp-frame positions in the object AABB (default 100)')
    p.add_argument('--orientations', type=_positive_int, default=50,
                   help='grasp-frame orientations from the SO(3) grid (default 50)')
    p.add_argument('--friction', type=_positive_float, default=0.5,
                   help='Coulomb friction coefficient, at most 0.5 (default 0.5)')
    p.add_argument('--workers', type=_positive_int, default=1, help='processes (default 1)')
    p.add_argument('--max-grasps', type=_positive_int, default=None, help='cut the list')
    p.add_argument('--contact-model', choices=CONTACT_MODELS, default='reach',
                   help="finger workspace model of the contact search: 'reach' (default) or "
                        "the paper's sphere sets ('spheres')")
    p.add_argument('--ranking', choices=RANKINGS, default='robust',
                   help="'robust' (default: curvature weighted by the force a 1 N load needs) "
                        "or the paper's curvature ranking ('paper')")
    p.add_argument('--validate', type=_non_negative_int, default=0, metavar='N',
                   help='replay the best N grasps in MuJoCo (see validate) before writing')
    p.add_argument('--cache-dir', default=str(DEFAULT_CACHE), help='cache folder')
    p.add_argument('--no-cache', action='store_true', help='neither read nor write the cache')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    p.add_argument('--output', '-o', required=True, help='grasp list JSON to write')
    s = sub.add_parser('show', help='print the best grasps of a list as a table')
    s.add_argument('list', help='grasp list JSON')
    s.add_argument('--top', type=_positive_int, default=10, help='rows (default 10)')
    sel = sub.add_parser('select', help='best grasps valid in a scene (world frame)')
    sel.add_argument('list', help='grasp list JSON')
    sel.add_argument('--object-pose', nargs=7, type=float, default=[0, 0, 0, 0, 0, 0, 1],
                     metavar=('X', 'Y', 'Z', 'QX', 'QY', 'QZ', 'QW'),
                     help='object pose in the world (m, quaternion x y z w)')
    sel.add_argument('--plane', nargs=4, type=float, metavar=('NX', 'NY', 'NZ', 'D'),
                     help='support plane n.x = d; the solid is below it (n.x <= d)')
    sel.add_argument('--obstacles', help='obstacle YAML (boxes, cylinders, spheres, meshes)')
    sel.add_argument('--approach', type=_positive_float, default=0.10,
                     help='pre-grasp retreat distance (m, default 0.1)')
    sel.add_argument('--max', type=_positive_int, default=10, help='grasps to return')
    sel.add_argument('--arm', help="arm description YAML or shipped arm ('arm6')")
    sel.add_argument('--base', nargs=4, type=float, metavar=('X', 'Y', 'Z', 'YAW'),
                     help='fixed arm base pose (m, rad); default: sampled in a ring')
    sel.add_argument('--base-ring', nargs=3, type=float, default=[0.3, 0.9, 30],
                     metavar=('RMIN', 'RMAX', 'N'),
                     help='ring of base positions around the object (default 0.3 0.9 30)')
    ren = sub.add_parser('render', help='PNG of the best grasps (hand, contacts, cones)')
    ren.add_argument('list', help='grasp list JSON')
    ren.add_argument('--top', type=_positive_int, default=4, help='best N grasps (default 4)')
    ren.add_argument('--grasp', type=_non_negative_int, help='only the grasp of this rank')
    ren.add_argument('--size', nargs=2, type=_positive_int, default=[1200, 900],
                     metavar=('W', 'H'), help='picture size in pixels (default 1200 900)')
    ren.add_argument('--output', '-o', required=True, help='PNG file to write')
    cur = sub.add_parser('render-curvature', help="PNG of an object's curvature score")
    cur.add_argument('object', help='object mesh')
    cur.add_argument('--scale', type=_positive_float, default=1.0, help='mesh units to metres')
    cur.add_argument('--size', nargs=2, type=_positive_int, default=[900, 800],
                     metavar=('W', 'H'))
    cur.add_argument('--output', '-o', required=True, help='PNG file to write')
    wsp = sub.add_parser('render-workspace', help="PNG of a hand's finger workspace spheres")
    wsp.add_argument('hand', help="hand description YAML or shipped hand ('sah_right')")
    wsp.add_argument('--size', nargs=2, type=_positive_int, default=[1000, 800],
                     metavar=('W', 'H'))
    wsp.add_argument('--cache-dir', default=str(DEFAULT_CACHE), help='cache folder')
    wsp.add_argument('--output', '-o', required=True, help='PNG file to write')
    val = sub.add_parser('validate', help='replay the best grasps of a list in MuJoCo '
                         '(DexGraspBench protocol) and store each result in the list')
    val.add_argument('list', help='grasp list JSON (updated in place unless -o)')
    val.add_argument('--top', type=_positive_int, default=30, help='grasps to replay (30)')
    val.add_argument('--cache-dir', default=str(DEFAULT_CACHE),
                     help='cache folder (convex decompositions)')
    val.add_argument('--output', '-o', help='write the validated list here instead')
    hnd = sub.add_parser('hand', help='what was understood of a hand: fingers, joints, '
                         'closing signs, couplings, tip models (and a PNG)')
    hnd.add_argument('hand', help="hand description YAML or shipped hand ('allegro_right')")
    hnd.add_argument('--cache-dir', default=str(DEFAULT_CACHE), help='cache folder')
    hnd.add_argument('--output', '-o', help='PNG of the hand, tip models and workspaces')
    exp = sub.add_parser('export', help='glTF binary (GLB) of a grasp: object and posed hand')
    exp.add_argument('list', help='grasp list JSON')
    exp.add_argument('--grasp', type=_non_negative_int, default=0, help='rank (default 0)')
    exp.add_argument('--output', '-o', required=True, help='GLB file to write')
    r = sub.add_parser('replay', help='republish (or print) an MCAP recording of the node')
    r.add_argument('recording', help='MCAP file written by grasp_planner_node')
    r.add_argument('--print', action='store_true', dest='print_only',
                   help='print the messages instead of publishing them')
    r.add_argument('--rate', type=_positive_float, default=1.0, help='time scale (default 1)')
    r.add_argument('--hold', type=float, default=5.0,
                   help='seconds to stay up after the last message (default 5)')
    batch_command.add_parser(sub, str(DEFAULT_CACHE), _positive_int)
    rec = sub.add_parser('recover', help='rewrite a recording cut short (a killed node: no '
                         'summary, no footer) into a complete MCAP file')
    rec.add_argument('recording', help='MCAP file written by grasp_planner_node')
    rec.add_argument('--output', '-o', help='file to write (default: rewrite in place)')
    return parser


def _summary(result: GraspList) -> str:
    from .core.object_model import mesh_summary

    st = result.stats
    stages = st.get('stages', {})
    cached = ' (loaded from cache)' if st.get('cached') else ''
    mesh = f"object: {mesh_summary(st['object'])}\n" if 'object' in st else ''
    return (f"{mesh}frames tried: {st.get('frames')}  with >= 3 filtered contacts: "
            f"{stages.get('contacts_found', 0)}  force closure: {stages.get('force_closure', 0)}"
            f"  grasps: {len(result.grasps)}  seconds: {st.get('seconds')}{cached}")


def _cmd_plan(args: argparse.Namespace) -> int:
    from .core.frame_workers import one_blas_thread
    from .core.planner import PlannerParams, plan
    from .core.resources import resolve_object

    params = PlannerParams(positions=args.positions, orientations=args.orientations,
                           friction=args.friction, max_grasps=args.max_grasps,
                           contact_model=args.contact_model, physics_top=args.validate,
                           ranking=args.ranking)
    bar = None

    def show_progress(done: int, total: int, found: int) -> None:
        nonlocal bar
        if bar is None:
            from tqdm import tqdm
            bar = tqdm(total=total, unit='frame', file=sys.stderr, leave=False)
        bar.n = done
        bar.set_postfix(grasps=found, refresh=False)
        bar.refresh()

    progress = None if args.no_progress else show_progress
    one_blas_thread()  # this process only plans: a few % faster, half the CPU time
    try:
        result = plan(args.hand, resolve_object(args.object), args.scale, params,
                      workers=args.workers,
                      cache_dir=None if args.no_cache else args.cache_dir, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    write_grasp_list(result, args.output)
    print(_summary(result))
    print(f'wrote {args.output}')
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    result = read_grasp_list(args.list)
    print(f"hand {result.hand.get('name')}  object {result.object.get('name')}  "
          f"friction {result.friction_coefficient}  grasps {len(result.grasps)}")
    print(f"{'rank':>4} {'quality':>7} {'contacts':<28} {'palm position (m)':<26}")
    for g in result.grasps[:args.top]:
        pos = ' '.join(f'{v:+.3f}' for v in g.palm_pose['position'])
        fingers = ','.join(c.finger for c in g.contacts)
        print(f'{g.rank:>4} {g.quality:>7.3f} {fingers:<28} {pos:<26}')
    return 0


def _list_parts(path: str):
    """Load the grasp list at ``path``, its hand model and its object mesh (paths resolved)."""
    from .core.hand import load_hand
    from .core.object_model import load_mesh

    grasp_list = read_grasp_list(path)
    base = Path(path).resolve().parent
    refs = {}
    for what, value in (('hand', grasp_list.hand.get('description', '')),
                        ('object', grasp_list.object.get('mesh', ''))):
        ref = Path(value)
        if not value:
            raise PlannerInputError(path, f'the list names no {what} file')
        refs[what] = ref if ref.is_absolute() else base / ref
    mesh = load_mesh(refs['object'], float(grasp_list.object.get('scale', 1.0)))
    return grasp_list, load_hand(refs['hand']), mesh


def _output(path: str, suffix: str) -> str:
    if Path(path).suffix.lower() != suffix:
        raise PlannerInputError(path, f'output file must end in {suffix}')
    return path


def _ranks(grasp_list: GraspList, top: int, rank: int | None) -> list[int]:
    known = [g.rank for g in grasp_list.grasps]
    if not known:
        raise PlannerInputError('grasp list', 'the list has no grasps')
    if rank is not None and rank not in known:
        raise PlannerInputError('--grasp', f'no grasp of rank {rank} (ranks 0 to '
                                f'{max(known)})')
    return [rank] if rank is not None else known[:top]


def _cmd_render(args: argparse.Namespace) -> int:
    out = _output(args.output, '.png')
    from .core.render import render_grasps

    grasp_list, hand, mesh = _list_parts(args.list)
    ranks = _ranks(grasp_list, args.top, args.grasp)
    render_grasps(hand, grasp_list, mesh, ranks, out, tuple(args.size))
    print(f'wrote {out} ({len(ranks)} grasps)')
    return 0


def _cmd_render_curvature(args: argparse.Namespace) -> int:
    out = _output(args.output, '.png')
    from .core.object_model import load_mesh, normalised_curvature, vertex_mean_curvature
    from .core.render import render_curvature

    mesh = load_mesh(args.object, args.scale)
    render_curvature(mesh, normalised_curvature(vertex_mean_curvature(mesh)), out,
                     f'{Path(args.object).stem}: curvature score', tuple(args.size))
    print(f'wrote {out}')
    return 0


def _cmd_render_workspace(args: argparse.Namespace) -> int:
    out = _output(args.output, '.png')
    from .core.hand import load_hand
    from .core.workspace_cache import load_workspaces
    from .core.render import render_workspaces
    from .core.workspace import WorkspaceParams

    hand = load_hand(args.hand)
    workspaces = load_workspaces(hand, WorkspaceParams(), Path(args.cache_dir))
    render_workspaces(hand, workspaces, out, tuple(args.size))
    print(f'wrote {out}')
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .core.validation import validate_list

    out = args.output or args.list
    grasp_list = read_grasp_list(args.list)
    count = min(args.top, len(grasp_list.grasps))
    with tqdm(total=count, unit='grasp', file=sys.stderr, leave=False) as bar:
        def show(done: int, total: int, held: int) -> None:
            bar.n = done
            bar.set_postfix(held=held, refresh=False)
            bar.refresh()
        summary = validate_list(grasp_list, count, Path(args.cache_dir), show)
    write_grasp_list(grasp_list, out)
    print(f"physics: {summary['held']} of {summary['validated']} grasps hold "
          f"({summary['success_rate']:.0%}); {summary['grasps_per_second']} grasps/s, "
          f"{summary['seconds']} s with {summary['setup_seconds']} s of set-up")
    print(f'wrote {out}')
    return 0


def _cmd_hand(args: argparse.Namespace) -> int:
    out = _output(args.output, '.png') if args.output else None
    from .core.hand import load_hand
    from .core.hand_report import describe

    hand = load_hand(args.hand)
    print(describe(hand))
    if out is not None:
        from .core.workspace_cache import load_workspaces
        from .core.render import render_workspaces
        from .core.workspace import WorkspaceParams

        workspaces = load_workspaces(hand, WorkspaceParams(), Path(args.cache_dir))
        render_workspaces(hand, workspaces, out, tips=True)
        print(f'wrote {out}')
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    out = _output(args.output, '.glb')
    from .core.grasp_list import atomic_write_bytes
    from .core.scene import export_glb, grasp_scene

    grasp_list, hand, mesh = _list_parts(args.list)
    [rank] = _ranks(grasp_list, 1, args.grasp)
    scene = grasp_scene(hand, grasp_list, rank, mesh)
    atomic_write_bytes(out, export_glb(scene))
    print(f'wrote {out} (object, {len(scene.hand)} hand shapes, {len(scene.contacts)} '
          'contacts with friction cones)')
    return 0


def _cmd_select(args: argparse.Namespace) -> int:
    from scipy.spatial.transform import Rotation

    from .core.environment import Environment, Obstacle, pose_matrix
    from .core.planner import hand_grasp_centre
    from .core.selection import GraspSelector

    grasp_list, hand, _ = _list_parts(args.list)
    env = Environment.from_yaml(args.obstacles) if args.obstacles else Environment([])
    if args.plane:
        env = Environment(env.obstacles + [Obstacle('plane', tuple(args.plane))])
    pose = pose_matrix(args.object_pose[:3], args.object_pose[3:], '--object-pose')
    selector = GraspSelector(hand, grasp_list, hand_grasp_centre(hand), args.approach)
    arm, bases = None, None
    if args.arm:
        from .core.arm import ArmModel, ring_bases
        arm = ArmModel(args.arm)
        if args.base:
            bases = [pose_matrix(args.base[:3], Rotation.from_euler('z', args.base[3])
                                 .as_quat(), '--base')]
        else:
            r_min, r_max, count = args.base_ring
            bases = ring_bases(pose[:3, 3], r_min, r_max, int(count))
    result = selector.select(pose, env, args.max, arm, bases)
    print(f'{len(result.grasps)} valid grasps among the first {result.examined} of '
          f'{len(grasp_list.grasps)}; rejected: {dict(result.rejected) or "none"}')
    print(f"{'rank':>4} {'quality':>7}  palm position (world, m)   orientation (x y z w)")
    for s in result.grasps:
        q = Rotation.from_matrix(s.palm_pose[:3, :3]).as_quat()
        p = ' '.join(f'{v:+.3f}' for v in s.palm_pose[:3, 3])
        arm_text = ''
        if s.arm is not None:
            b = s.arm.base[:3, 3]
            arm_text = (f'   base {b[0]:+.2f} {b[1]:+.2f}  arm ' +
                        ' '.join(f'{v:+.2f}' for v in s.arm.q))
        print(f'{s.rank:>4} {s.grasp.quality:>7.3f}  {p}   '
              f'{" ".join(f"{v:+.3f}" for v in q)}{arm_text}')
    return 0


def _cmd_replay(args: argparse.Namespace) -> int:
    from .ros.replay import print_recording, replay  # ROS only for this command
    path = Path(args.recording)
    if not path.is_file():
        raise PlannerInputError(str(path), 'recording not found')
    try:
        count = print_recording(path) if args.print_only else replay(path, args.rate, args.hold)
    except (ValueError, KeyError, EOFError) as exc:
        raise PlannerInputError(str(path), f'not a readable MCAP recording: {exc}') from None
    print(f'{"printed" if args.print_only else "replayed"} {count} messages from {path}')
    return 0


def _cmd_recover(args: argparse.Namespace) -> int:
    from .ros.recording import recover  # ROS only for this command
    path = Path(args.recording)
    if not path.is_file():
        raise PlannerInputError(str(path), 'recording not found')
    target = Path(args.output) if args.output else path
    try:
        count = recover(path, target)
    except ValueError as exc:
        raise PlannerInputError(str(path), f'not a readable MCAP recording: {exc}') from None
    print(f'recovered {count} messages into {target}')
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``grasp-planner``."""
    logging.basicConfig(level=logging.WARNING, format='grasp-planner: warning: %(message)s')
    logging.getLogger('trimesh').setLevel(logging.ERROR)
    args = _parser().parse_args(argv)
    try:
        commands = {'plan': _cmd_plan, 'show': _cmd_show, 'select': _cmd_select,
                    'render': _cmd_render, 'render-curvature': _cmd_render_curvature,
                    'render-workspace': _cmd_render_workspace, 'export': _cmd_export,
                    'replay': _cmd_replay, 'recover': _cmd_recover, 'hand': _cmd_hand,
                    'validate': _cmd_validate, 'batch': batch_command.run}
        return commands[args.command](args)
    except PlannerInputError as exc:
        print(f'grasp-planner: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('grasp-planner: interrupted', file=sys.stderr)
        return 130


def run() -> None:
    """Console entry point: ``main``, then exit without the interpreter's last collection.

    Everything is written and closed by then; frozen objects are left to the operating
    system instead of a final garbage collection over every module (0.13 s of each
    command, with numpy, scipy, trimesh and pinocchio loaded). atexit handlers still run.
    """
    code = main()
    gc.freeze()
    sys.exit(code)


if __name__ == '__main__':
    run()
