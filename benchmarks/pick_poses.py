"""Picks of objects in every way they lie: bench_pick's ``--shapes`` mode.

For each object of the chosen sets (``tuning`` and ``test``: the generated shapes of
core/objects/generated.py; ``shipped``: bench_pick's six objects), every resting pose
whose probability is at least 5 % (trimesh's stable poses, the ones a tossed object
comes to rest in), ``per_pose`` placements with a random yaw each; each settles in the
simulation, the selection picks the grasps, the first (then up to three) is executed
(core/picking). The pose is classed ``low`` when the object rests less than 6 cm high,
else ``upright`` when it is the object's most probable pose, else ``lying``. With
``--pick-checks K`` the lists carry K picks per resting pose tried in physics
(core/picking/support_picks.py), which the selection answers first.
"""
from __future__ import annotations

import argparse
import json
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import trimesh

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.objects.generated import SETS, write_shapes
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.objects.supports import centre_of_mass
from grasp_planner_ros.core.physics.convex import convex_parts
from grasp_planner_ros.core.picking.scene import build_scene
from grasp_planner_ros.core.picking.support_picks import plan_with_picks
from grasp_planner_ros.core.picking.trials import run_trials
from grasp_planner_ros.core.search.planner import PlannerParams, hand_grasp_centre
from grasp_planner_ros.core.selection.environment import Environment, Obstacle
from grasp_planner_ros.core.selection.selector import GraspSelector

MIN_PROBABILITY = 0.05
LOW_HEIGHT = 0.06  # m
TABLE = Obstacle('plane', (0.0, 0.0, 1.0, 0.0))
CLASSES = ('upright', 'lying', 'low')


def resting_poses(mesh: trimesh.Trimesh) -> list[tuple[np.ndarray, float, str]]:
    """(pose on the table z = 0 (4x4, m), probability, class) of each pose of >= 5 %."""
    transforms, probabilities = trimesh.poses.compute_stable_poses(
        mesh, center_mass=centre_of_mass(mesh), sigma=0.0, n_samples=1, threshold=0.0)
    out = []
    for k, (pose, p) in enumerate(zip(transforms, probabilities)):
        if p < MIN_PROBABILITY:
            continue
        height = float(np.ptp(mesh.vertices @ np.asarray(pose)[2, :3]))
        kind = 'low' if height < LOW_HEIGHT else ('upright' if k == 0 else 'lying')
        out.append((np.asarray(pose), float(p), kind))
    return out


def table_list(args: argparse.Namespace, hand: str, path: Path, scale: float,
               positions: int, orientations: int, cache: Path):
    """The list of one object as the benchmark's options ask (supports, squeeze, checks).

    ``args.frames_scale`` multiplies both frame counts (denser lists).
    """
    grow = args.frames_scale
    return plan_with_picks(hand, path, scale,
                           PlannerParams(positions=round(positions * grow),
                                         orientations=round(orientations * grow),
                                         supports=args.supports,
                                         squeeze_force=args.squeeze_force,
                                         table_press=args.table_press,
                                         pick_checks=args.pick_checks), cache_dir=cache)


def objects_of(sets: list[str], shipped: list, folder: Path) -> list[tuple]:
    """(set, name, mesh path, scale, positions, orientations) of every object asked for."""
    out = []
    for name in sets:
        if name == 'shipped':
            out += [('shipped', o[0], o[1], o[2], o[3], o[4]) for o in shipped]
        else:
            for shape, path in write_shapes(folder, SETS[name]).items():
                out.append((name, shape, path, 1.0, 60, 60))
    return out


def run(args: argparse.Namespace, cache: Path, shipped: list, root: Path) -> None:
    """Print a table per hand (by set and pose class) and write out/bench_poses.json."""
    objects = objects_of(args.shapes, shipped, root / 'out' / 'generated_shapes')
    rng = np.random.default_rng(args.seed)
    rows = []
    for hand_name in args.hands:
        hand = load_hand(hand_name)
        centre = hand_grasp_centre(hand, cache)
        counts: dict = defaultdict(Counter)
        failures: dict = defaultdict(Counter)
        start = time.perf_counter()
        for group, name, path, scale, positions, orientations in objects:
            grasps = table_list(args, hand_name, path, scale, positions, orientations, cache)
            mesh = load_mesh(path, scale)
            selector = GraspSelector(hand, grasps, centre, object_mesh=mesh)
            env = Environment([TABLE])
            scene = build_scene(hand, convex_parts(mesh, cache), env, cache_dir=cache)
            for pose, probability, kind in resting_poses(mesh):
                report = run_trials(scene, selector, env, pose, mesh.vertices, args.per_pose,
                                    int(rng.integers(1 << 31)))
                for trial in report.trials:
                    for key in ((group, kind), (group, 'all')):
                        counts[key]['trials'] += 1
                        counts[key]['first'] += trial.first_try
                        counts[key]['within'] += trial.picked
                        if not trial.first_try:
                            failures[key][trial.first_failure] += 1
                    rows.append({'hand': hand_name, 'set': group, 'object': name,
                                 'class': kind, 'probability': round(probability, 3),
                                 'grasps': len(grasps.grasps), **trial.to_dict()})
                    if args.verbose:
                        print(f'  {hand_name} {name} {kind} p={probability:.2f}: '
                              f'{"picked" if trial.first_try else trial.first_failure}'
                              f' ranks {trial.ranks}', flush=True)
        seconds = time.perf_counter() - start
        print(f'\n{hand_name} ({seconds:.0f} s)\n\n| set | pose | trials | first try | '
              'within 3 | first-try failures |\n|---|---|---|---|---|---|')
        for group in args.shapes:
            for kind in CLASSES + ('all',):
                c = counts[(group, kind)]
                if not c['trials']:
                    continue
                n = c['trials']
                fails = ', '.join(f'{a} {b}' for a, b in
                                  sorted(failures[(group, kind)].items())) or '-'
                print(f"| {group} | {kind} | {n} | {c['first']} ({c['first'] / n:.0%}) | "
                      f"{c['within']} ({c['within'] / n:.0%}) | {fails} |", flush=True)
    out = root / 'out' / 'bench_poses.json'
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))
