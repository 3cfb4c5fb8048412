#!/usr/bin/env python3
"""Planner benchmark on the horse (shared/objects/horse.off), SAH hand.

1. The planner on about 5000 frames, 1 and 2 workers.
2. The planner and the two baselines (benchmarks/baselines.py) on the same subset of
   those frames with the same checks (force direction, sharp edges, force closure):
   time, valid grasps, speed-up ratios.
3. Scaling with mesh size (the horse subdivided) and with the frame count.
Prints markdown tables; writes out/bench.json. Timings are wall-clock on this machine.
"""
from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import numpy as np
import trimesh

from grasp_planner_ros.core.filters import force_axis, force_direction_ok, sharp_edge_ok
from grasp_planner_ros.core.planner import PlannerParams, build_planner, plan
from grasp_planner_ros.core.stability import is_force_closure

from baselines import BruteForce, CloseUntilContact, planner_contacts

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
            and sharp_edge_ok(c[4], planner.sharp_distance)]
    if len(kept) < 3:
        return False
    return is_force_closure(np.array([c[1] for c in kept]), np.array([c[2] for c in kept]),
                            prm.friction, planner.obj.centre, planner.obj.char_length,
                            prm.cone_edges)


def compare(positions: int, orientations: int, stride: int) -> list[dict]:
    """Planner vs baselines on every ``stride``-th frame."""
    planner = build_planner('sah_right', HORSE, 1.0,
                            PlannerParams(positions=positions, orientations=orientations))
    frames = range(0, len(planner.frames), stride)
    rows = []
    methods = [('planner (spheres + tree)', lambda f: planner_contacts(planner, f)),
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
    logging.getLogger('trimesh').setLevel(logging.ERROR)
    results: dict = {}
    prm = PlannerParams(positions=args.positions, orientations=args.orientations)
    print('## Planner, horse, SAH\n\n| workers | frames | grasps | seconds |\n|---|---|---|---|')
    results['planner'] = []
    for workers in (1, 2):
        g = plan('sah_right', HORSE, 1.0, prm, workers=workers)
        row = {'workers': workers, 'frames': g.stats['frames'], 'grasps': len(g.grasps),
               'seconds': g.stats['seconds'], 'stages': g.stats['stages']}
        results['planner'].append(row)
        print(f"| {workers} | {row['frames']} | {row['grasps']} | {row['seconds']} |")
    print('\nStages (1 worker):', results['planner'][0]['stages'])

    rows = compare(args.positions, args.orientations, args.stride)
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
        g = plan('sah_right', path, 1.0, small)
        row = {'triangles': len(mesh.faces), 'frames': g.stats['frames'],
               'grasps': len(g.grasps), 'seconds': g.stats['seconds']}
        results['mesh_size'].append(row)
        print(f"| {row['triangles']} | {row['frames']} | {row['grasps']} | {row['seconds']} |")
        mesh = mesh.subdivide()
    print('\n## Frame count, horse, 1 worker\n\n| frames | grasps | seconds |\n|---|---|---|')
    results['frames'] = []
    counts = [(40, 25), (100, 56)] if args.quick else [(40, 25), (100, 56), (160, 140)]
    for pos, ori in counts:
        g = plan('sah_right', HORSE, 1.0, PlannerParams(positions=pos, orientations=ori))
        row = {'frames': g.stats['frames'], 'grasps': len(g.grasps),
               'seconds': g.stats['seconds']}
        results['frames'].append(row)
        print(f"| {row['frames']} | {row['grasps']} | {row['seconds']} |")
    (out / 'bench.json').write_text(json.dumps(results, indent=1))


if __name__ == '__main__':
    main()
