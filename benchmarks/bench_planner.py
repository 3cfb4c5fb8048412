#!/usr/bin/env python3
"""Planner benchmark on the horse (shared/objects/horse.off), SAH hand.

0. The hand models (Algorithm 1 and the reach maps), computed once per hand and cached.
1. The planner on about 5000 frames with the hand models cached (as the CLI and the
   node run it after the first time), each contact model; 1 worker three times
   (median, min, max), and 2 workers.
2. The planner and the two baselines (benchmarks/baselines.py) on the same subset of
   those frames with the same checks (force direction, sharp edges, force closure):
   time, valid grasps, speed-up ratios.
3. Scaling with mesh size (the horse subdivided) and with the frame count.
Prints markdown tables; writes out/bench.json. Timings are wall-clock on this machine.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from grasp_planner_ros.core.quality.filters import force_axis, force_direction_ok
from grasp_planner_ros.core.quality.stability import is_force_closure
from grasp_planner_ros.core.search.planner import PlannerParams, build_planner, plan, planning_hand
from grasp_planner_ros.core.search.models.workspace_cache import load_workspaces

from baselines import BruteForce, CloseUntilContact, planner_contacts
from machine import machine_line  # noqa: E402 (benchmarks/ is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
HORSE = ROOT.parent / 'shared' / 'objects' / 'horse.off'


def valid(planner, frame, found) -> bool:
    """The same checks for every method: filters then force closure."""
    if found is None:
        return False
    q, contacts = found
    rot = planner.frames.palm_pose(frame)[:3, :3]
    hand, prm = planner.hand, planner.params
    kept = [c for c in contacts
            if force_direction_ok(rot @ force_axis(hand, q, hand.fingers[c[0]]), c[2],
                                  prm.force_angle_deg)
            and c[4]]
    if len(kept) < 3:
        return False
    return is_force_closure(np.array([c[1] for c in kept]), np.array([c[2] for c in kept]),
                            prm.friction, planner.obj.centre, planner.obj.char_length,
                            prm.cone_edges)


class HandCache:
    """A cache folder holding only the SAH hand models; each plan gets a fresh copy.

    So every plan() computes its grasp list (nothing cached) but not the hand models:
    they are cached under the key the planner asks for (the hand with its joint margin).
    """

    def __init__(self, params: PlannerParams) -> None:
        self.root = Path(tempfile.mkdtemp(prefix='bench_hand_'))
        start = time.perf_counter()
        # The hand the planner plans with (joint margin applied): its models' cache key.
        load_workspaces(planning_hand('sah_right', params), params.workspace,
                        self.root / 'hand')
        self.seconds = time.perf_counter() - start

    def fresh(self) -> Path:
        """Return a new cache folder with the hand models in it."""
        folder = Path(tempfile.mkdtemp(dir=self.root))
        shutil.copytree(self.root / 'hand' / 'workspaces', folder / 'workspaces')
        return folder


def compare(params: PlannerParams, stride: int, hand_dir: Path) -> list[dict]:
    """Planner (both contact models) vs baselines on every ``stride``-th frame."""
    planner = build_planner('sah_right', HORSE, 1.0, params, hand_dir)
    paper = build_planner('sah_right', HORSE, 1.0,
                          dataclasses.replace(params, contact_model='spheres'), hand_dir)
    frames = range(0, len(planner.frames), stride)
    rows = []
    methods = [('planner (reach map + tree)', lambda f: planner_contacts(planner, f)),
               ('planner, paper model (sphere sets + tree)',
                lambda f: planner_contacts(paper, f)),
               ('(a) brute-force IK', BruteForce(planner).contacts),
               ('(b) close until contact', CloseUntilContact(planner).contacts)]
    for name, method in methods:
        start = time.perf_counter()
        found = [(f, method(f)) for f in frames]
        seconds = time.perf_counter() - start
        rows.append({'method': name, 'frames': len(frames), 'seconds': round(seconds, 2),
                     'valid': sum(valid(planner, f, r) for f, r in found)})
    return rows


def main() -> None:
    """Run every measurement and print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--positions', type=int, default=100)
    ap.add_argument('--orientations', type=int, default=56)
    ap.add_argument('--stride', type=int, default=10, help='baseline subset: every n-th frame')
    ap.add_argument('--quick', action='store_true', help='smaller scaling runs')
    args = ap.parse_args()
    print(machine_line() + '\n', flush=True)
    logging.getLogger('trimesh').setLevel(logging.ERROR)
    results: dict = {}
    prm = PlannerParams(positions=args.positions, orientations=args.orientations)
    hand = HandCache(prm)
    results['hand_models_seconds'] = round(hand.seconds, 2)
    print(f'Hand models (once per hand, then cached): {hand.seconds:.2f} s\n')
    print('## Planner, horse, SAH, hand models cached\n\n| contact model | workers | frames | '
          'grasps | seconds (median of runs) | runs |\n|---|---|---|---|---|---|')
    results['planner'] = []
    for model, workers, repeats in (('reach', 1, 3), ('reach', 2, 1), ('spheres', 1, 1)):
        params = dataclasses.replace(prm, contact_model=model)
        runs = [plan('sah_right', HORSE, 1.0, params, workers=workers, cache_dir=hand.fresh())
                for _ in range(repeats)]
        seconds = [g.stats['seconds'] for g in runs]
        g = runs[0]
        row = {'contact_model': model, 'workers': workers, 'frames': g.stats['frames'],
               'grasps': len(g.grasps), 'seconds': statistics.median(seconds),
               'runs': seconds, 'stages': g.stats['stages']}
        results['planner'].append(row)
        print(f"| {model} | {workers} | {row['frames']} | {row['grasps']} | {row['seconds']} | "
              f"{', '.join(str(x) for x in seconds)} |")
    print('\nStages (reach, 1 worker):', results['planner'][0]['stages'])

    rows = compare(prm, args.stride, hand.root / 'hand')
    results['baselines'] = rows
    ours = rows[0]
    print('\n## Same frames, same checks\n\n| method | frames | valid grasps | seconds | '
          'planner speed-up |\n|---|---|---|---|---|')
    for r in rows:
        ratio = r['seconds'] / ours['seconds'] if ours['seconds'] else float('nan')
        print(f"| {r['method']} | {r['frames']} | {r['valid']} | {r['seconds']} | "
              f"{ratio:.1f}x |")

    print('\n## Mesh size (horse subdivided), 1 worker\n\n| triangles | frames | grasps | '
          'seconds |\n|---|---|---|---|')
    results['mesh_size'] = []
    mesh = trimesh.load(HORSE)
    out = ROOT / 'out'
    out.mkdir(exist_ok=True)
    small = PlannerParams(positions=40, orientations=25) if args.quick else \
        PlannerParams(positions=60, orientations=40)
    for level in range(4):
        path = out / f'horse_sub{level}.ply'
        mesh.export(path)
        g = plan('sah_right', path, 1.0, small, cache_dir=hand.fresh())
        row = {'triangles': len(mesh.faces), 'frames': g.stats['frames'],
               'grasps': len(g.grasps), 'seconds': g.stats['seconds']}
        results['mesh_size'].append(row)
        print(f"| {row['triangles']} | {row['frames']} | {row['grasps']} | {row['seconds']} |")
        mesh = mesh.subdivide()
    print('\n## Frame count, horse, 1 worker\n\n| frames | grasps | seconds |\n|---|---|---|')
    results['frames'] = []
    counts = [(40, 25), (100, 56)] if args.quick else [(40, 25), (100, 56), (160, 140)]
    for pos, ori in counts:
        g = plan('sah_right', HORSE, 1.0, PlannerParams(positions=pos, orientations=ori),
                 cache_dir=hand.fresh())
        row = {'frames': g.stats['frames'], 'grasps': len(g.grasps),
               'seconds': g.stats['seconds']}
        results['frames'].append(row)
        print(f"| {row['frames']} | {row['grasps']} | {row['seconds']} |")
    (out / 'bench.json').write_text(json.dumps(results, indent=1))
    shutil.rmtree(hand.root, ignore_errors=True)


if __name__ == '__main__':
    main()
