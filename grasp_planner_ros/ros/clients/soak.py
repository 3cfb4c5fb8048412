"""Soak client: several processes call ``get_grasps`` at once and check every answer.

Each client process takes its own requests (object, count, Grasp[] or packed form) in
turn, and compares every answer with the reference answer it got first for the same
request: a request answered only after a resend (client.call_service), a lost answer
(none after all resends), a failure or an answer that differs (a mixed-up response) is
counted. Prints calls/s and latency percentiles; the exit status is 1 when
anything went wrong. Used by ``benchmarks/bench_load.py`` (8 clients, 60 s) and the
reliability tests (shorter).
"""
from __future__ import annotations

import argparse
import multiprocessing
import statistics
import sys
import time
from dataclasses import dataclass, field

import rclpy
from grasp_planner_interfaces.srv import GetGrasps
from rclpy.executors import SingleThreadedExecutor

from .client import call_service


@dataclass
class ClientReport:
    """What one client saw: calls answered, problems, latencies (ms)."""

    calls: int = 0
    retried: int = 0
    lost: int = 0
    failed: int = 0
    mismatched: int = 0
    latencies_ms: list[float] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)


def _fingerprint(resp, packed: bool) -> tuple:
    """Return what must be identical between two answers to the same request."""
    if packed:
        p = resp.packed_grasps
        return (p.header.frame_id, p.id_prefix, tuple(p.ranks), tuple(p.palm_poses),
                tuple(p.joint_positions))
    return tuple((g.id, g.palm_pose.header.frame_id, g.quality, g.palm_pose.pose.position.x,
                  tuple(g.joint_state.position)) for g in resp.grasps)


def _client(index: int, service: str, requests: list[tuple[str, int, bool]], seconds: float,
            timeout: float, retry_after: float, out) -> None:
    """Body of one client process: call ``service`` for ``seconds``, put a ClientReport."""
    rclpy.init()
    node = rclpy.create_node(f'soak_client_{index}')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    client = node.create_client(GetGrasps, service)
    report = ClientReport()
    references: dict[tuple[str, int, bool], tuple] = {}
    try:
        if not client.wait_for_service(timeout_sec=60):
            report.problems.append(f'{service} not available')
            return
        end = time.monotonic() + seconds
        turn = 0
        while time.monotonic() < end:
            obj, count, packed = requests[(index + turn) % len(requests)]
            turn += 1
            t0 = time.perf_counter()
            resp, sent = call_service(executor, client, GetGrasps.Request(
                object_id=obj, max_count=count, packed=packed), timeout, retry_after)
            report.retried += sent > 1
            dt = (time.perf_counter() - t0) * 1000
            if resp is None:
                report.lost += 1
                report.problems.append(f'call {turn}: no answer for {obj}/{count} in '
                                       f'{timeout} s')
                continue
            report.calls += 1
            report.latencies_ms.append(dt)
            if not resp.success:
                report.failed += 1
                report.problems.append(f'{obj}/{count}: {resp.message}')
                continue
            fingerprint = _fingerprint(resp, packed)
            key = (obj, count, packed)
            if references.setdefault(key, fingerprint) != fingerprint:
                report.mismatched += 1
                report.problems.append(f'{obj}/{count}: answer differs from the first one')
    finally:
        out.put((index, report))
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def run_soak(service: str, objects: list[str], clients: int = 8, seconds: float = 60.0,
             counts: tuple[int, ...] = (1, 10, 100), timeout: float = 30.0,
             retry_after: float = 5.0) -> list[ClientReport]:
    """Run ``clients`` client processes for ``seconds`` and return their reports.

    A request unanswered for ``retry_after`` s is sent again (counted as retried); one
    unanswered for ``timeout`` s is lost.
    """
    requests = [(o, c, packed) for o in objects for c in counts for packed in (False, True)]
    ctx = multiprocessing.get_context('spawn')  # a fresh rclpy in every client
    out = ctx.Queue()
    procs = [ctx.Process(target=_client, args=(i, service, requests, seconds, timeout,
                                               retry_after, out))
             for i in range(clients)]
    for p in procs:
        p.start()
    reports = dict(out.get(timeout=seconds + 180) for _ in procs)
    for p in procs:
        p.join(30)
    return [reports[i] for i in range(clients)]


def summary(reports: list[ClientReport], seconds: float) -> dict[str, float]:
    """Totals over all clients: calls, calls/s, problems, p50 / p99 latency (ms)."""
    latencies = sorted(t for r in reports for t in r.latencies_ms)
    calls = sum(r.calls for r in reports)
    return {'clients': len(reports), 'calls': calls, 'calls_per_s': calls / seconds,
            'retried': sum(r.retried for r in reports), 'lost': sum(r.lost for r in reports),
            'failed': sum(r.failed for r in reports),
            'mismatched': sum(r.mismatched for r in reports),
            'p50_ms': statistics.median(latencies) if latencies else float('nan'),
            'p99_ms': latencies[int(0.99 * (len(latencies) - 1))] if latencies
            else float('nan')}


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``grasp_planner_soak``."""
    parser = argparse.ArgumentParser(prog='grasp_planner_soak', description=__doc__.split(
        '\n')[0])
    parser.add_argument('--service', default='/grasp_planner/get_grasps')
    parser.add_argument('--objects', nargs='+', default=['mug'])
    parser.add_argument('--clients', type=int, default=8)
    parser.add_argument('--seconds', type=float, default=60.0)
    args = parser.parse_args(argv)
    if args.clients <= 0 or args.seconds <= 0:
        parser.error('--clients and --seconds must be positive')
    reports = run_soak(args.service, args.objects, args.clients, args.seconds)
    totals = summary(reports, args.seconds)
    print(' '.join(f'{k}={v:.1f}' if isinstance(v, float) else f'{k}={v}'
                   for k, v in totals.items()))
    for r in reports:
        for problem in r.problems[:3]:
            print(f'problem: {problem}', file=sys.stderr)
    return 1 if totals['lost'] or totals['failed'] or totals['mismatched'] else 0


if __name__ == '__main__':
    sys.exit(main())
