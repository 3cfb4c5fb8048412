"""``grasp-planner``: the command line over the planner API.

Commands, one module per family: planning.py (plan, show, validate, hand), selection.py
(select), picking.py (pick-sim), pictures.py (render, render-curvature, render-workspace,
export), recordings.py (replay, recover) and batch/command.py (batch); arguments.py holds
what they share.

User errors print one line ``grasp-planner: error: <thing>: <problem>`` and exit 2,
with no traceback and nothing written. The parser needs nothing heavy: each command
imports what it uses (numpy, scipy, trimesh, pinocchio, mujoco, ray, rclpy) when it
runs, so ``--help`` and argument errors answer at once.
"""
from __future__ import annotations

import argparse
import gc
import logging
import sys

from ..batch import command as batch_command
from ..core.base.errors import PlannerInputError
from . import picking, pictures, planning, recordings, selection
from .arguments import DEFAULT_CACHE, Command, positive_int


def parser() -> tuple[argparse.ArgumentParser, dict[str, Command]]:
    """Return the ``grasp-planner`` parser and each command's function, by command name."""
    top = argparse.ArgumentParser(prog='grasp-planner', description=__doc__.split('\n')[0])
    sub = top.add_subparsers(dest='command', required=True)
    commands: dict[str, Command] = {}
    for family in (planning, selection, picking, pictures, recordings):
        commands.update(family.add_parsers(sub))
    batch_command.add_parser(sub, str(DEFAULT_CACHE), positive_int)
    commands['batch'] = batch_command.run
    return top, commands


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``grasp-planner``."""
    logging.basicConfig(level=logging.WARNING, format='grasp-planner: warning: %(message)s')
    logging.getLogger('trimesh').setLevel(logging.ERROR)
    top, commands = parser()
    args = top.parse_args(argv)
    try:
        return commands[args.command](args)
    except PlannerInputError as exc:
        print(f'grasp-planner: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('grasp-planner: interrupted', file=sys.stderr)
        return 130


def run() -> None:
    """Console entry point: ``main``, then exit without the interpreter's last collection.

    Everything is written and closed by then; frozen objects are left to the operating
    system instead of a final garbage collection over every module (0.13 s of each
    command, with numpy, scipy, trimesh and pinocchio loaded). atexit handlers still run.
    """
    code = main()
    gc.freeze()
    sys.exit(code)
