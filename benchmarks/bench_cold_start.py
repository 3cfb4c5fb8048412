#!/usr/bin/env python3
"""Node cold start: config/default.yaml (SAH; mug, box and can at 60 x 60 frames), 2 workers.

Time from starting ``grasp_planner_node`` to its "serving 3 objects" log line, i.e.
until every list is computed and the selection models are warm: with an empty cache
folder (hand models computed too) and with only the hand models cached. Best of
``--runs``. Prints a markdown table; writes out/bench_cold_start.json.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from machine import machine_line  # noqa: E402 (benchmarks/ is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
NODE = Path(sys.executable).parent / 'grasp_planner_node'


def cold_start(cache: Path, log: Path, timeout: float = 600.0) -> float:
    """Seconds from the node's start to "serving"; the node is stopped afterwards."""
    env = {**os.environ, 'ROS_DOMAIN_ID': str(60 + os.getpid() % 30),
           'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    start = time.perf_counter()
    with open(log, 'w') as out:
        proc = subprocess.Popen([str(NODE), '--ros-args', '--params-file',
                                 str(ROOT / 'config' / 'default.yaml'), '-p', 'workers:=2',
                                 '-p', f'cache_dir:={cache}'], stdout=out,
                                stderr=subprocess.STDOUT, env=env)
    try:
        while 'serving ' not in log.read_text():
            if proc.poll() is not None or time.perf_counter() - start > timeout:
                raise SystemExit(f'node did not come up:\n{log.read_text()}')
            time.sleep(0.05)
        return time.perf_counter() - start
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)


def main() -> None:
    """Measure both cases and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--runs', type=int, default=3)
    args = ap.parse_args()
    print(machine_line() + '\n', flush=True)
    root = Path(tempfile.mkdtemp(prefix='bench_cold_'))
    models = root / 'models'
    cold_start(models, root / 'first.log')  # fills the hand models (and the lists)
    for entry in models.glob('*.json'):
        entry.unlink()
    rows = {'empty cache': [], 'hand models cached': []}
    for i in range(args.runs):
        empty = root / f'empty{i}'
        rows['empty cache'].append(round(cold_start(empty, root / f'e{i}.log'), 2))
        warm = root / f'warm{i}'
        shutil.copytree(models / 'workspaces', warm / 'workspaces')
        rows['hand models cached'].append(round(cold_start(warm, root / f'w{i}.log'), 2))
    print('## Node cold start, config/default.yaml, 2 workers: start to "serving 3 objects"\n')
    print('| cache | best (s) | runs (s) |\n|---|---|---|')
    for name, runs in rows.items():
        print(f"| {name} | {min(runs)} | {', '.join(map(str, runs))} |")
    out = ROOT / 'out'
    out.mkdir(exist_ok=True)
    (out / 'bench_cold_start.json').write_text(json.dumps(rows, indent=1))
    shutil.rmtree(root, ignore_errors=True)


if __name__ == '__main__':
    main()
