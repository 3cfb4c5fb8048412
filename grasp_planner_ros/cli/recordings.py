"""Commands over the node's MCAP recordings: replay (or print) and recover."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..core.base.errors import PlannerInputError
from .arguments import Command, positive_float


def add_parsers(sub: argparse._SubParsersAction) -> dict[str, Command]:
    """Add replay and recover to ``sub``; return their functions."""
    r = sub.add_parser('replay', help='republish (or print) an MCAP recording of the node')
    r.add_argument('recording', help='MCAP file written by grasp_planner_node')
    r.add_argument('--print', action='store_true', dest='print_only',
                   help='print the messages instead of publishing them')
    r.add_argument('--rate', type=positive_float, default=1.0, help='time scale (default 1)')
    r.add_argument('--hold', type=float, default=5.0,
                   help='seconds to stay up after the last message (default 5)')
    rec = sub.add_parser('recover', help='rewrite a recording cut short (a killed node: no '
                         'summary, no footer) into a complete MCAP file')
    rec.add_argument('recording', help='MCAP file written by grasp_planner_node')
    rec.add_argument('--output', '-o', help='file to write (default: rewrite in place)')
    return {'replay': replay_command, 'recover': recover_command}


def replay_command(args: argparse.Namespace) -> int:
    """Republish (or print) the messages of a recording."""
    from ..ros.bags.replay import print_recording, replay  # ROS only for this command
    path = Path(args.recording)
    if not path.is_file():
        raise PlannerInputError(str(path), 'recording not found')
    try:
        count = print_recording(path) if args.print_only else replay(path, args.rate, args.hold)
    except (ValueError, KeyError, EOFError) as exc:
        raise PlannerInputError(str(path), f'not a readable MCAP recording: {exc}') from None
    print(f'{"printed" if args.print_only else "replayed"} {count} messages from {path}')
    return 0


def recover_command(args: argparse.Namespace) -> int:
    """Rewrite a recording cut short into a complete MCAP file."""
    from ..ros.bags.recording import recover  # ROS only for this command
    path = Path(args.recording)
    if not path.is_file():
        raise PlannerInputError(str(path), 'recording not found')
    target = Path(args.output) if args.output else path
    try:
        count = recover(path, target)
    except ValueError as exc:
        raise PlannerInputError(str(path), f'not a readable MCAP recording: {exc}') from None
    print(f'recovered {count} messages into {target}')
    return 0
