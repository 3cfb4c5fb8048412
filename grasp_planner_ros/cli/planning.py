"""Commands that make and read grasp lists: plan, show, validate, hand."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..core.base.errors import PlannerInputError
from ..core.base.options import (COMPLETIONS, CONTACT_MODELS, CONTACT_SEARCHES, RANKINGS,
                                 SQUEEZE_FORCE)
from ..core.lists.grasp_list import GraspList, read_grasp_list, write_grasp_list
from .arguments import (DEFAULT_CACHE, Command, ProgressBar, non_negative_int, output_path,
                        positive_float, positive_int)


def add_parsers(sub: argparse._SubParsersAction) -> dict[str, Command]:
    """Add plan, show, validate and hand to ``sub``; return their functions."""
    p = sub.add_parser('plan', help='compute (or load from the cache) a sorted grasp list')
    p.add_argument('--hand', required=True,
                   help="hand description YAML, or a shipped hand: 'sah_right', 'tri_finger'")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument('--object', help='object mesh (STL, OBJ, PLY, OFF, DAE, GLB)')
    what.add_argument('--cloud', help="or a segmented cloud of it from one depth view (PLY, "
                      "PCD, .npy N x 3; m): its frame is the list's object frame")
    p.add_argument('--viewpoint', nargs=3, type=float, metavar=('X', 'Y', 'Z'),
                   help="with --cloud: the camera's position in the cloud's frame (m)")
    p.add_argument('--support', nargs=4, type=float, metavar=('A', 'B', 'C', 'D'),
                   help='with --cloud: the table the object stands on, a x + b y + c z + d = '
                        '0 in the cloud\'s frame, normal up (its points are dropped)')
    p.add_argument('--completion', choices=COMPLETIONS, default='mirror',
                   help="with --cloud: what is assumed of the unseen back: 'mirror' (default: "
                        "the object is symmetric about a plane square to the table, contacts "
                        "on the mirrored back too) or 'none' (the volume hidden behind the "
                        "seen surface is solid, contacts on the seen surface only)")
    p.add_argument('--depth', type=positive_float, default=None, metavar='M',
                   help="with --cloud --completion none: how far (m) the hidden volume "
                        "reaches behind the seen surface (default: the cloud's width)")
    p.add_argument('--scale', type=positive_float, default=1.0,
                   help='factor from mesh units to metres (0.001 for millimetres)')
    p.add_argument('--positions', type=positive_int, default=100,
                   help='grasp-frame positions in the object AABB (default 100)')
    p.add_argument('--orientations', type=positive_int, default=50,
                   help='grasp-frame orientations from the SO(3) grid (default 50)')
    p.add_argument('--friction', type=positive_float, default=0.5,
                   help='Coulomb friction coefficient, at most 0.5 (default 0.5)')
    p.add_argument('--workers', type=positive_int, default=1, help='processes (default 1)')
    p.add_argument('--max-grasps', type=positive_int, default=None, help='cut the list')
    p.add_argument('--contact-model', choices=CONTACT_MODELS, default='reach',
                   help="finger workspace model of the contact search: 'reach' (default) or "
                        "the paper's sphere sets ('spheres')")
    p.add_argument('--contacts', choices=CONTACT_SEARCHES, default='auto',
                   help="where fingers touch: 'auto' (default: fingers with one or two motors "
                        "close until they touch, on any phalanx; the others' tips by IK), "
                        "'tips' (every tip by IK, the paper) or 'links' (every finger closes)")
    p.add_argument('--ranking', choices=RANKINGS, default='robust',
                   help="'robust' (default: curvature weighted by the force a 1 N load needs) "
                        "or the paper's curvature ranking ('paper')")
    p.add_argument('--supports', type=non_negative_int, default=0, metavar='N',
                   help="also plan for the object's N most probable resting poses on a "
                        "table: grasps clear of it, for picks (default 0: the paper's list)")
    p.add_argument('--squeeze-force', type=positive_float, default=SQUEEZE_FORCE, metavar='N',
                   help='newtons per contact the squeeze posture pushes with (default '
                        f'{SQUEEZE_FORCE:g}; '
                        'the pick benchmark lifts 0.2 kg objects more often at 10)')
    p.add_argument('--table-press', type=float, default=0.0, metavar='M',
                   help='with --supports (or --support): how far (m) below the table a '
                        'fingertip may be put in a grasp posture, so that it presses the '
                        'table and pinches a low object at its sides (default 0: every link '
                        'clears the table)')
    p.add_argument('--pick-checks', type=non_negative_int, default=0, metavar='K',
                   help='with --supports: per resting pose, execute the grasps in a MuJoCo '
                        'pick from a table until K lift the object, and record which did '
                        '(the selection answers those first; default 0)')
    p.add_argument('--validate', type=non_negative_int, default=0, metavar='N',
                   help='replay the best N grasps in MuJoCo (see validate) before writing')
    p.add_argument('--cache-dir', default=str(DEFAULT_CACHE), help='cache folder')
    p.add_argument('--no-cache', action='store_true', help='neither read nor write the cache')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    p.add_argument('--output', '-o', required=True, help='grasp list JSON to write')
    s = sub.add_parser('show', help='print the best grasps of a list as a table')
    s.add_argument('list', help='grasp list JSON')
    s.add_argument('--top', type=positive_int, default=10, help='rows (default 10)')
    val = sub.add_parser('validate', help='replay the best grasps of a list in MuJoCo '
                         '(DexGraspBench protocol) and store each result in the list')
    val.add_argument('list', help='grasp list JSON (updated in place unless -o)')
    val.add_argument('--top', type=positive_int, default=30, help='grasps to replay (30)')
    val.add_argument('--cache-dir', default=str(DEFAULT_CACHE),
                     help='cache folder (convex decompositions)')
    val.add_argument('--output', '-o', help='write the validated list here instead')
    hnd = sub.add_parser('hand', help='what was understood of a hand: fingers, joints, '
                         'closing signs, couplings, tip models (and a PNG)')
    hnd.add_argument('hand', help="hand description YAML or shipped hand ('allegro_right')")
    hnd.add_argument('--cache-dir', default=str(DEFAULT_CACHE), help='cache folder')
    hnd.add_argument('--output', '-o', help='PNG of the hand, tip models and workspaces')
    return {'plan': plan_command, 'show': show_command, 'validate': validate_command,
            'hand': hand_command}


def summary(result: GraspList) -> str:
    """Return the lines ``plan`` prints: the object, the frames per stage, the grasps, the time."""
    from ..core.objects.model import mesh_summary

    st = result.stats
    stages = st.get('stages', {})
    cached = ' (loaded from cache)' if st.get('cached') else ''
    mesh = f"object: {mesh_summary(st['object'])}\n" if 'object' in st else ''
    return (f"{mesh}frames tried: {st.get('frames')}  with >= 3 filtered contacts: "
            f"{stages.get('contacts_found', 0)}  force closure: {stages.get('force_closure', 0)}"
            + (f"  on supports: {stages.get('support_grasps', 0)}" if 'supports' in st else '')
            + f"  grasps: {len(result.grasps)}  seconds: {st.get('seconds')}{cached}"
            + (f"\nresting poses with a pick tried in physics: "
               f"{sum(bool(r['picked']) for r in st['support_picks'])} of "
               f"{len(st['support_picks'])}" if 'support_picks' in st else ''))


def plan_command(args: argparse.Namespace) -> int:
    """Compute (or load) a list and write it, with a progress bar on stderr."""
    from ..core.base.resources import resolve_object
    from ..core.search.sampling.frame_workers import one_blas_thread
    from ..core.search.planner import PlannerParams

    params = PlannerParams(positions=args.positions, orientations=args.orientations,
                           friction=args.friction, max_grasps=args.max_grasps,
                           contact_model=args.contact_model, contacts=args.contacts,
                           physics_top=args.validate, supports=args.supports,
                           squeeze_force=args.squeeze_force, pick_checks=args.pick_checks,
                           table_press=args.table_press, ranking=args.ranking)
    one_blas_thread()  # this process only plans: a few % faster, half the CPU time
    if args.pick_checks and not args.supports and args.cloud is None:
        raise PlannerInputError('--pick-checks', 'needs --supports (the resting poses to try)')
    if args.cloud is None:
        for name in ('viewpoint', 'support', 'depth'):
            if getattr(args, name) is not None:
                raise PlannerInputError(f'--{name}', 'only with --cloud')
    elif args.pick_checks and args.support is None:
        raise PlannerInputError('--pick-checks', 'with --cloud needs --support (the table the '
                                'solid stands on while the picks are tried)')
    elif args.viewpoint is None:
        raise PlannerInputError('--viewpoint', "needed with --cloud: the camera's position in "
                                "the cloud's frame (m) tells the seen side from the hidden one")
    with ProgressBar('frame', 'grasps') as bar, ProgressBar('pose', 'poses') as poses:
        cache = None if args.no_cache else args.cache_dir
        progress = None if args.no_progress else bar
        if args.cloud is not None:
            result = plan_cloud(args, params, cache, progress)
        elif args.pick_checks:  # MuJoCo and the selection: imported only when asked for
            from ..core.picking.support_picks import plan_with_picks
            result = plan_with_picks(
                args.hand, resolve_object(args.object), args.scale, params,
                workers=args.workers, cache_dir=cache, progress=progress,
                pick_progress=None if args.no_progress else lambda a, b: poses(a, b, a))
        else:
            from ..core.search.planner import plan
            result = plan(args.hand, resolve_object(args.object), args.scale, params,
                          workers=args.workers, cache_dir=cache, progress=progress)
    write_grasp_list(result, args.output)
    print(summary(result))
    print(f'wrote {args.output}')
    return 0


def plan_cloud(args: argparse.Namespace, params, cache: str | None, progress):
    """Plan from ``--cloud``: the solid goes to the cache's clouds/ (or beside the list)."""
    from ..core.base.point_files import read_points
    from ..core.search.cloud_plans import plan_from_cloud

    solids = Path(cache) / 'clouds' if cache else Path(args.output).resolve().parent
    checks = None
    if args.pick_checks:  # MuJoCo: imported only when asked for
        from ..core.picking.support_picks import pick_pass
        checks = pick_pass(args.hand, args.pick_checks, cache, coarse=True)
    return plan_from_cloud(args.hand, read_points(args.cloud), args.viewpoint, params,
                           solids_dir=solids, support=args.support, depth=args.depth,
                           completion=args.completion, workers=args.workers, cache_dir=cache,
                           progress=progress, pick_pass=checks)


def show_command(args: argparse.Namespace) -> int:
    """Print the best grasps of a list as a table."""
    result = read_grasp_list(args.list)
    print(f"hand {result.hand.get('name')}  object {result.object.get('name')}  "
          f"friction {result.friction_coefficient}  grasps {len(result.grasps)}")
    print(f"{'rank':>4} {'quality':>7} {'contacts':<28} {'palm position (m)':<26}")
    for g in result.grasps[:args.top]:
        pos = ' '.join(f'{v:+.3f}' for v in g.palm_pose['position'])
        fingers = ','.join(c.finger for c in g.contacts)
        print(f'{g.rank:>4} {g.quality:>7.3f} {fingers:<28} {pos:<26}')
    return 0


def validate_command(args: argparse.Namespace) -> int:
    """Replay the best grasps in MuJoCo and write the results into the list."""
    from ..core.physics.validation import validate_list

    out = args.output or args.list
    grasp_list = read_grasp_list(args.list)
    count = min(args.top, len(grasp_list.grasps))
    with ProgressBar('grasp', 'held') as bar:
        summary = validate_list(grasp_list, count, Path(args.cache_dir), bar)
    write_grasp_list(grasp_list, out)
    print(f"physics: {summary['held']} of {summary['validated']} grasps hold "
          f"({summary['success_rate']:.0%}); {summary['grasps_per_second']} grasps/s, "
          f"{summary['seconds']} s with {summary['setup_seconds']} s of set-up")
    print(f'wrote {out}')
    return 0


def hand_command(args: argparse.Namespace) -> int:
    """Print what was understood of a hand (and draw it with its workspaces)."""
    out = output_path(args.output, '.png') if args.output else None
    from ..core.hand.model import load_hand
    from ..core.hand.report import describe

    hand = load_hand(args.hand)
    print(describe(hand))
    if out is not None:
        from ..core.pictures.render import render_workspaces
        from ..core.search.models.workspace import WorkspaceParams
        from ..core.search.models.workspace_cache import load_workspaces

        workspaces = load_workspaces(hand, WorkspaceParams(), Path(args.cache_dir))
        render_workspaces(hand, workspaces, out, tips=True)
        print(f'wrote {out}')
    return 0
