"""``grasp-planner batch``: the command-line side of the Ray batch (runner.py)."""
from __future__ import annotations

import argparse
import sys
from typing import Any


def add_parser(sub: Any, default_cache: str, positive_int: Any) -> None:
    """Add the ``batch`` subcommand to the CLI's subparsers."""
    b = sub.add_parser('batch', help='plan every (hand, object) pair of a catalogue on Ray '
                       '(resumes: pairs already done are skipped)')
    b.add_argument('catalogue', help='catalogue YAML (hands, objects, options) or a folder '
                   'of meshes')
    b.add_argument('--out', required=True, help='output folder: lists and index.jsonl')
    b.add_argument('--workers', type=positive_int, default=2,
                   help='CPUs of the local Ray instance (default 2)')
    b.add_argument('--address', help="an existing Ray cluster ('auto', or host:port of "
                   "'ray start --head'); default: a local instance")
    b.add_argument('--hand', action='append', dest='hands',
                   help='hand (repeatable): replaces the catalogue\'s hands; for a folder '
                   'default sah_right')
    b.add_argument('--positions', type=positive_int, help='replaces the catalogue value')
    b.add_argument('--orientations', type=positive_int, help='replaces the catalogue value')
    b.add_argument('--cache-dir', default=default_cache,
                   help='hand-model cache on every worker')
    b.add_argument('--no-progress', action='store_true', help='no progress bar')


def run(args: argparse.Namespace) -> int:
    """Run a batch; exit status 1 when some pair failed (the index says why)."""
    from .catalogue import read_catalogue  # the planner and Ray: only when a batch runs
    from .runner import run_batch

    options = {k: getattr(args, k) for k in ('positions', 'orientations')
               if getattr(args, k) is not None}
    catalogue = read_catalogue(args.catalogue, args.hands, options)
    pairs = len(catalogue.pairs())
    bar = None
    if not args.no_progress:
        from tqdm import tqdm
        bar = tqdm(total=pairs, unit='pair', file=sys.stderr, leave=False)

    def show(entry: dict[str, Any]) -> None:
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(f"{entry['object']}: {entry['status']}", refresh=True)
        if entry['status'] == 'failed':
            text = f"failed: {entry['hand']} / {entry['object']}: {entry['error']}"
            if bar is not None:
                bar.write(text, file=sys.stderr)
            else:
                print(text, file=sys.stderr)
    try:
        summary = run_batch(catalogue, args.out, args.workers, args.address,
                            args.cache_dir, show)
    finally:
        if bar is not None:
            bar.close()
    print(f'{pairs} pairs: {summary.done} done now, {summary.skipped} done before, '
          f'{summary.failed} failed; {summary.seconds:.1f} s; index: {args.out}/index.jsonl')
    return 1 if summary.failed else 0
