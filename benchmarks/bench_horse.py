#!/usr/bin/env python3
"""The headline speed figure: the whole ``grasp-planner plan`` command on the horse.

SAH, ``--positions 70 --orientations 72`` (75 x 72 = 5400 frames), one worker, hand
models cached (each run gets a fresh cache folder holding only them, so the list is
computed from scratch), best of ``--runs``. With ``--baseline DIR`` (a checkout of
another commit, e.g. ``git worktree add /tmp/base <commit>``) the same command runs
from that tree too, interleaved, so the two are compared in the same minutes. Then a
stage table: where the time of one in-process run goes (wall seconds per stage, timers
around the planner's own functions), and the start-up: a bare interpreter, importing the
planning path, ``grasp-planner --help`` and the horse's command again with its list in the
cache, each in a fresh interpreter, best of 5, with the five costliest imports of the
planning path (``python -X importtime``) per tree.
Prints markdown; writes out/bench_horse.json.
"""
from __future__ import annotations

import argparse
import functools
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from machine import machine_line  # noqa: E402 (benchmarks/ is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
HORSE = ROOT.parent / 'shared' / 'objects' / 'horse.off'
ARGS = ['--hand', 'sah_right', '--object', str(HORSE), '--positions', '70',
        '--orientations', '72', '--workers', '1', '--no-progress']


def tree_env(tree: Path) -> dict[str, str]:
    """The environment that runs ``tree``'s package instead of the installed one."""
    return {**os.environ, 'PYTHONPATH': str(tree)}


def command(tree: Path, cache: Path, out: Path) -> tuple[float, str]:
    """Run ``grasp-planner plan`` from ``tree``; (wall seconds, its summary line)."""
    env = tree_env(tree)
    start = time.perf_counter()
    r = subprocess.run([sys.executable, '-m', 'grasp_planner_ros.cli', 'plan', *ARGS,
                        '--cache-dir', str(cache), '-o', str(out)], env=env,
                       capture_output=True, text=True, cwd=tree)
    seconds = time.perf_counter() - start
    if r.returncode != 0:
        raise SystemExit(f'plan failed in {tree}:\n{r.stdout}{r.stderr}')
    return seconds, [line for line in r.stdout.splitlines() if 'grasps:' in line][-1]


STARTUP = {'interpreter (`python -c pass`)': ['-c', 'pass'],
           'import the planning path (`core.search.planner`)':
           ['-c', 'import grasp_planner_ros.core.search.planner'],
           '`grasp-planner --help`': ['-m', 'grasp_planner_ros.cli', '--help']}


CACHED = 'the horse\'s `grasp-planner plan`, its list in the cache'


def startup(tree: Path, runs: int = 5) -> dict[str, float]:
    """Best wall seconds of each STARTUP command from ``tree``, a fresh interpreter each."""
    env = tree_env(tree)
    best = {}
    for name, argv in STARTUP.items():
        times = []
        for _ in range(runs):
            start = time.perf_counter()
            subprocess.run([sys.executable, *argv], env=env, cwd=tree, check=True,
                           capture_output=True)
            times.append(time.perf_counter() - start)
        best[name] = min(times)
    return best


def costliest_imports(tree: Path, count: int = 5) -> list[tuple[str, float]]:
    """The top-level packages whose import costs the planning path most (cumulative s)."""
    env = tree_env(tree)
    r = subprocess.run([sys.executable, '-X', 'importtime', '-c',
                        'import grasp_planner_ros.core.search.planner'], env=env, cwd=tree,
                       check=True, capture_output=True, text=True)
    cost: dict[str, float] = {}
    for line in r.stderr.splitlines():
        if not line.startswith('import time:') or 'self [us]' in line:
            continue
        _, cumulative, name = (part.strip() for part in line[len('import time:'):].split('|'))
        top = name.split('.')[0]
        if top != 'grasp_planner_ros':
            cost[top] = max(cost.get(top, 0.0), int(cumulative) / 1e6)
    return sorted(cost.items(), key=lambda kv: -kv[1])[:count]


def fresh_cache(tree: Path, root: Path) -> Path:
    """A cache folder holding only the hand models of ``tree``'s code (made once)."""
    models = root / f'models_{abs(hash(str(tree)))}'
    if not models.exists():
        command(tree, models, root / 'warm.json')  # fills models/ (and a list: removed)
        for entry in models.glob('*.json'):
            entry.unlink()
    folder = Path(tempfile.mkdtemp(dir=root))
    shutil.copytree(models / 'workspaces', folder / 'workspaces')
    return folder


def stages() -> dict[str, float]:
    """Wall seconds per stage of one in-process run (hand models cached)."""
    from grasp_planner_ros.core.search import planner
    from grasp_planner_ros.core.search.contact_search import candidates, contacts
    from grasp_planner_ros.core.search.models import collision
    from grasp_planner_ros.core.search.sampling import frame_workers
    totals: dict[str, float] = defaultdict(float)

    def timed(owner, name: str, label: str) -> None:
        original = getattr(owner, name)

        @functools.wraps(original)
        def wrapper(*args, **kwargs):
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                totals[label] += time.perf_counter() - start
        setattr(owner, name, wrapper)
    timed(contacts.ContactSearch, '_free_posture', '- free postures (compiled)')
    timed(collision.HandCollider, 'palm_collides', '- palm collision tests')
    timed(collision.HandCollider, 'fingers_inside', '- links inside the object (per grasp)')
    timed(candidates.CandidateFinder, 'frame_pools', '- candidates: near samples, reach (batched)')
    timed(contacts.ContactSearch, '_first_contact',
          '- candidate loops (compiled: order, IK, cap, collisions, force axes)')
    timed(planner.Planner, 'evaluate', '- filters, force closure, peak-force LP')
    timed(planner, 'closes', '-- force closure')
    timed(planner, 'peak_force_of', '-- peak-force LP (robust ranking)')
    from grasp_planner_ros.core.hand.model import load_hand
    models = Path(tempfile.mkdtemp())
    params = planner.PlannerParams(positions=70, orientations=72)
    planner.build_planner(load_hand('sah_right'), HORSE, 1.0, params, models)  # models
    start = time.perf_counter()
    built = planner.build_planner(load_hand('sah_right'), HORSE, 1.0, params, models)
    totals['object model, collider, search set-up'] = time.perf_counter() - start
    start = time.perf_counter()
    found, _ = frame_workers.run_frames(built, 1, None)
    totals['frames (all of the search and evaluation)'] = time.perf_counter() - start
    start = time.perf_counter()
    built.to_grasp_list(found, {})
    totals['ranking, postures, list'] = time.perf_counter() - start
    shutil.rmtree(models, ignore_errors=True)
    order = ['object model, collider, search set-up',
             'frames (all of the search and evaluation)'] + \
        sorted(k for k in totals if k.startswith('-') and not k.startswith('--'))
    order.insert(order.index('- filters, force closure, peak-force LP') + 1, '-- force closure')
    order.insert(order.index('-- force closure') + 1, '-- peak-force LP (robust ranking)')
    return {name: totals[name] for name in order + ['ranking, postures, list']}


def main() -> None:
    """Time the command (and a baseline), then the stages."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--runs', type=int, default=3)
    ap.add_argument('--baseline', type=Path, help='checkout of the commit to compare with')
    args = ap.parse_args()
    print(machine_line() + '\n', flush=True)
    root = Path(tempfile.mkdtemp(prefix='bench_horse_'))
    trees = {'this tree': ROOT}
    if args.baseline:
        trees['baseline'] = args.baseline.resolve()
    for tree in trees.values():  # bytecode, as an installed package has it (pip compiles)
        subprocess.run([sys.executable, '-m', 'compileall', '-q', str(tree / 'grasp_planner_ros')],
                       check=True, capture_output=True)
    runs: dict[str, list[float]] = {name: [] for name in trees}
    summary = {}
    for _ in range(args.runs):
        for name, tree in trees.items():
            seconds, summary[name] = command(tree, fresh_cache(tree, root), root / 'h.json')
            runs[name].append(round(seconds, 2))
    print('## Horse, SAH, 5400 frames, one worker, hand models cached: the whole command\n')
    print('| code | best of runs (s) | runs (s) | result |\n|---|---|---|---|')
    for name in trees:
        print(f'| {name} | {min(runs[name])} | {", ".join(map(str, runs[name]))} | '
              f'{summary[name].split("  grasps:")[1].split("seconds")[0].strip()} grasps |')
    if args.baseline:
        print(f"\nRatio (baseline / this tree, best of runs): "
              f"{min(runs['baseline']) / min(runs['this tree']):.2f}")
    grasps = {name: int(summary[name].split('  grasps:')[1].split()[0]) for name in trees}
    print('\nGrasps per second of the whole command (best of runs): ' + ', '.join(
        f'{name} {grasps[name] / min(runs[name]):.0f}' for name in trees))
    start_up = {name: startup(tree) for name, tree in trees.items()}
    for name, tree in trees.items():  # the same command, its list now in the cache
        cache = fresh_cache(tree, root)
        command(tree, cache, root / 'h.json')
        start_up[name][CACHED] = min(command(tree, cache, root / 'h.json')[0] for _ in range(5))
    print('\n## Start-up (a fresh interpreter each, best of 5, wall seconds)\n\n| step | '
          + ' | '.join(trees) + ' |\n|---|' + '---|' * len(trees))
    for step in [*STARTUP, CACHED]:
        print(f'| {step} | ' + ' | '.join(f'{start_up[n][step]:.2f}' for n in trees) + ' |')
    imports = {name: costliest_imports(tree) for name, tree in trees.items()}
    for name in trees:
        print(f'\nCostliest imports of the planning path, {name} (cumulative s): ' + ', '.join(
            f'{pkg} {sec:.2f}' for pkg, sec in imports[name]))
    table = stages()
    print('\n## Where the time goes (one in-process run, wall seconds; rows marked - are '
          'parts of the frames row, -- parts of the row above them)\n\n| stage | seconds |'
          '\n|---|---|')
    for name, seconds in table.items():
        print(f'| {name} | {seconds:.2f} |')
    out = ROOT / 'out'
    out.mkdir(exist_ok=True)
    (out / 'bench_horse.json').write_text(json.dumps(
        {'runs': runs, 'stages': table, 'grasps': grasps, 'startup': start_up,
         'imports': imports}, indent=1))
    shutil.rmtree(root, ignore_errors=True)


if __name__ == '__main__':
    main()
