#!/usr/bin/env python3
"""Physics benchmark: how many of each shipped hand's best 30 grasps hold in MuJoCo.

For each hand and object (horse 70 x 72 frames, the others 60 x 60; shared/objects and
the shipped objects), the list is planned (cached hand models) and its best 30 grasps
(curvature ranking, the paper's) are replayed with the DexGraspBench protocol
(core/physics.py). The same list re-sorted by the smallest peak contact force that
resists a 1 N load in each of the six directions (stability.peak_contact_force) is
replayed too, as the robustness-aware ranking that was tried. Prints a markdown table
(success rates, validation seconds, grasps per second); writes out/bench_physics.json.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from grasp_planner_ros.core.convex import convex_parts
from grasp_planner_ros.core.hand import load_hand
from grasp_planner_ros.core.object_model import load_mesh
from grasp_planner_ros.core.physics import PhysicsValidator
from grasp_planner_ros.core.planner import PlannerParams, plan
from grasp_planner_ros.core.resources import SHIPPED_OBJECTS
from grasp_planner_ros.core.stability import peak_contact_force

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / 'shared' / 'objects'
OBJECTS = [('horse', SHARED / 'horse.off', 1.0, 70, 72),
           ('mug', SHIPPED_OBJECTS / 'mug.obj', 1.0, 60, 60),
           ('bottle', SHARED / 'bottle.off', 0.001, 60, 60),
           ('teapot', SHARED / 'teapot.off', 0.001, 60, 60),
           ('box', SHIPPED_OBJECTS / 'box.stl', 1.0, 60, 60),
           ('can', SHIPPED_OBJECTS / 'can.stl', 1.0, 60, 60)]
HANDS = ['sah_right', 'tri_finger', 'allegro_right', 'allegro_left']


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--top', type=int, default=30)
    parser.add_argument('--cache-dir', default=str(ROOT / 'out' / 'bench_cache'))
    parser.add_argument('--hands', nargs='*', default=HANDS)
    args = parser.parse_args()
    cache = Path(args.cache_dir)
    rows = []
    print('| hand | object | grasps | best 30 hold (curvature) | best 30 hold (peak force) '
          '| validation s | grasps/s |')
    print('|---|---|---|---|---|---|---|')
    for hand_name in args.hands:
        hand = load_hand(hand_name)
        for name, path, scale, positions, orientations in OBJECTS:
            result = plan(hand_name, path, scale, PlannerParams(positions=positions,
                                                                orientations=orientations),
                          cache_dir=cache)
            mesh = load_mesh(path, scale)
            validator = PhysicsValidator(hand, convex_parts(mesh, cache))
            start = time.perf_counter()
            curvature = [validator.validate(g).success for g in result.grasps[:args.top]]
            seconds = time.perf_counter() - start
            centre = mesh.center_mass if mesh.is_watertight else np.average(
                mesh.triangles_center, axis=0, weights=mesh.area_faces)
            length = float(np.max(np.linalg.norm(mesh.vertices - centre, axis=1)))
            peak = [peak_contact_force(np.array([c.position for c in g.contacts]),
                                       np.array([c.normal for c in g.contacts]),
                                       result.friction_coefficient, centre, length)
                    for g in result.grasps]
            order = sorted(range(len(peak)), key=lambda i: peak[i])[:args.top]
            robust = [validator.validate(result.grasps[i]).success for i in order]
            n = len(curvature)
            row = {'hand': hand_name, 'object': name, 'grasps': len(result.grasps),
                   'validated': n, 'held_curvature': sum(curvature),
                   'held_peak_force': sum(robust), 'seconds': round(seconds, 2),
                   'grasps_per_second': round(n / seconds, 2) if n else 0.0}
            rows.append(row)
            rate = (lambda k: f'{k}/{n} ({k / n:.0%})' if n else '-')
            print(f"| {hand_name} | {name} | {row['grasps']} | {rate(row['held_curvature'])} | "
                  f"{rate(row['held_peak_force'])} | {row['seconds']} | "
                  f"{row['grasps_per_second']} |", flush=True)
    out = ROOT / 'out' / 'bench_physics.json'
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))


if __name__ == '__main__':
    main()
