"""Physics validation of a grasp list: its best grasps replayed in MuJoCo (physics/protocol.py).

Each validated grasp gets a ``physics`` entry (success, directions held, worst shift
and turn, penetration, contacts touched); the list's ``stats.physics`` gets the summary:
how many were validated and held, the success rate, the seconds and grasps per second,
and the protocol's name. The hand and object are read from the files the list names.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from ..hand.model import load_hand
from ..lists.grasp_list import GraspList
from ..objects.model import load_mesh
from .convex import convex_parts
from .protocol import PhysicsValidator

PROTOCOL = 'DexGraspBench force-closure test (shared/SIM_PROTOCOL.md), MuJoCo'
Progress = Callable[[int, int, int], None]  # (validated, total, held)


def validate_list(grasp_list: GraspList, top: int, cache_dir: Path | None = None,
                  progress: Progress | None = None) -> dict:
    """Validate the best ``top`` grasps of ``grasp_list`` in place; return the summary."""
    start = time.perf_counter()
    hand = load_hand(grasp_list.hand['description'])
    mesh = load_mesh(grasp_list.object['mesh'], float(grasp_list.object.get('scale', 1.0)))
    validator = PhysicsValidator(hand, convex_parts(mesh, cache_dir), cache_dir=cache_dir)
    setup = time.perf_counter() - start
    chosen = grasp_list.grasps[:top]
    held = 0
    for n, grasp in enumerate(chosen):
        outcome = validator.validate(grasp)
        grasp.physics = outcome.to_dict()
        held += outcome.success
        if progress is not None:
            progress(n + 1, len(chosen), held)
    seconds = time.perf_counter() - start
    replay = max(seconds - setup, 1e-9)
    summary = {'protocol': PROTOCOL, 'validated': len(chosen), 'held': held,
               'success_rate': round(held / len(chosen), 4) if chosen else 0.0,
               'seconds': round(seconds, 3), 'setup_seconds': round(setup, 3),
               'grasps_per_second': round(len(chosen) / replay, 2)}
    grasp_list.stats['physics'] = summary
    return summary
