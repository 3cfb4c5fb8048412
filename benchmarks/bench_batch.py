#!/usr/bin/env python3
"""Batch benchmark: ``grasp-planner batch`` on a local Ray instance, 1 and 2 workers.

The catalogue: the shared horse, bottle and teapot, the shipped mug, box and can, each
also at 0.8 and 1.2 x its size (18 pairs with the SAH), ``--positions`` x
``--orientations`` frames each. Hand models are cached beforehand (as on any machine
after its first batch); each run writes a fresh output folder. Reported: wall seconds
of the whole command (Ray start included), pairs per minute, and a resumed run (all
done). Prints a markdown table and an estimate for a 5000-object catalogue; writes
out/bench_batch.json.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from machine import machine_line  # noqa: E402 (benchmarks/ is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / 'shared' / 'objects'
SHIPPED = ROOT / 'grasp_planner_ros' / 'resources' / 'objects'
BASE = [('horse', SHARED / 'horse.off', 1.0), ('bottle', SHARED / 'bottle.off', 0.001),
        ('teapot', SHARED / 'teapot.off', 0.001), ('mug', SHIPPED / 'mug.obj', 1.0),
        ('box', SHIPPED / 'box.stl', 1.0), ('can', SHIPPED / 'can.stl', 1.0)]
CLI = Path(sys.executable).parent / 'grasp-planner'


def catalogue(path: Path, positions: int, orientations: int) -> int:
    """Write the catalogue; return its pair count."""
    lines = ['hands: [sah_right]', f'positions: {positions}',
             f'orientations: {orientations}', 'objects:']
    count = 0
    for name, mesh, scale in BASE:
        for factor in (0.8, 1.0, 1.2):
            lines.append(f'  - {{id: {name}_{int(factor * 100)}, mesh: {mesh}, '
                         f'scale: {scale * factor:g}}}')
            count += 1
    path.write_text('\n'.join(lines) + '\n')
    return count


def run(cat: Path, out: Path, cache: Path, workers: int) -> float:
    """Run the batch command; return its wall seconds."""
    start = time.perf_counter()
    r = subprocess.run([str(CLI), 'batch', str(cat), '--out', str(out), '--workers',
                        str(workers), '--cache-dir', str(cache), '--no-progress'],
                       capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if r.returncode != 0:
        raise SystemExit(f'batch failed:\n{r.stdout}{r.stderr}')
    return seconds


def main() -> None:
    """Run the measurements and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--positions', type=int, default=30)
    ap.add_argument('--orientations', type=int, default=72)
    args = ap.parse_args()
    print(machine_line() + '\n', flush=True)
    folder = Path(tempfile.mkdtemp(prefix='bench_batch_'))
    cache = folder / 'cache'
    warm = folder / 'warm.yaml'
    warm.write_text(f'hands: [sah_right]\npositions: 1\norientations: 1\nobjects:\n'
                    f"  - {{id: box, mesh: {SHIPPED / 'box.stl'}}}\n")
    run(warm, folder / 'warm', cache, 1)  # hand models into the workers' cache
    pairs = catalogue(folder / 'catalogue.yaml', args.positions, args.orientations)
    rows = []
    for workers in (1, 2):
        out = folder / f'out{workers}'
        seconds = run(folder / 'catalogue.yaml', out, cache, workers)
        resumed = run(folder / 'catalogue.yaml', out, cache, workers)
        entries = [json.loads(line) for line in (out / 'index.jsonl').read_text().splitlines()]
        grasps = sum(e['grasps'] for e in entries)
        pair_seconds = sum(e['seconds'] for e in entries)
        rows.append({'workers': workers, 'pairs': pairs, 'seconds': round(seconds, 1),
                     'pairs_per_minute': round(60.0 * pairs / seconds, 1),
                     'mean_pair_seconds': round(pair_seconds / pairs, 2),
                     'resumed_seconds': round(resumed, 1), 'grasps': grasps})
    frames = args.positions * args.orientations
    print(f'## Batch, SAH, {pairs} pairs, {frames} frames each, local Ray\n')
    print('| workers | seconds (whole command) | pairs / minute | mean seconds per pair '
          '(in its worker) | second run (all done) | grasps |\n|---|---|---|---|---|---|')
    for r in rows:
        print(f"| {r['workers']} | {r['seconds']} | {r['pairs_per_minute']} | "
              f"{r['mean_pair_seconds']} | {r['resumed_seconds']} | {r['grasps']} |")
    per_cpu = 60.0 / rows[0]['mean_pair_seconds']
    print(f'\nOne CPU plans {per_cpu:.0f} pairs per minute (mean pair time). A catalogue of '
          f'5000 objects with one hand on N nodes of C CPUs: about 5000 / ({per_cpu:.0f} '
          f'x N x C) minutes, e.g. {5000 / (per_cpu * 10 * 16):.1f} min on 10 nodes of '
          f'16 CPUs (Ray start and scheduling excluded).')
    out = ROOT / 'out'
    out.mkdir(exist_ok=True)
    (out / 'bench_batch.json').write_text(json.dumps(rows, indent=1))


if __name__ == '__main__':
    main()
