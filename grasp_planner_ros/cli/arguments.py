"""What the commands share: argument types, the default cache, the grasp list's files.

Argument errors name the option and the problem (argparse prints them and exits 2);
nothing here imports more than the standard library and the list format, so that
``--help`` answers at once.
"""
from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..core.base.errors import PlannerInputError
from ..core.lists.grasp_list import read_grasp_list

if TYPE_CHECKING:
    from ..core.lists.grasp_list import GraspList

Command = Callable[[argparse.Namespace], int]  # a command: parsed arguments -> exit code
DEFAULT_CACHE = Path(os.environ.get('XDG_CACHE_HOME', Path.home() / '.cache')) / \
    'grasp_planner_ros'


def int_at_least(minimum: int, wording: str):
    """Return an argparse type: an integer >= ``minimum``, else 'must be <wording>'."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'must be {wording}, got {text!r}') from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f'must be {wording}, got {value}')
        return value
    return parse


positive_int = int_at_least(1, 'a positive integer')
non_negative_int = int_at_least(0, 'an integer >= 0')


def positive_float(text: str) -> float:
    """Return ``text`` as a finite number > 0 (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text!r}') from None
    if not value > 0 or value == float('inf'):
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text}')
    return value


class ProgressBar:
    """A tqdm bar on stderr, made (and tqdm imported) at the first report; a Progress.

    Called with (done, total, value): ``value`` shows as ``label=value``. Use as a context
    manager so that the bar is closed however the work ends.
    """

    def __init__(self, unit: str, label: str) -> None:
        self.unit, self.label = unit, label
        self._bar: Any = None

    def __call__(self, done: int, total: int, value: int) -> None:
        """Show ``done`` of ``total`` and the value."""
        if self._bar is None:
            from tqdm import tqdm
            self._bar = tqdm(total=total, unit=self.unit, file=sys.stderr, leave=False)
        self._bar.n = done
        self._bar.set_postfix({self.label: value}, refresh=False)
        self._bar.refresh()

    def __enter__(self) -> 'ProgressBar':
        return self

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.close()


def list_parts(path: str) -> tuple[GraspList, Any, Any]:
    """Load the grasp list at ``path``, its hand model and its object mesh (paths resolved)."""
    from ..core.hand.model import load_hand
    from ..core.objects.model import load_mesh

    grasp_list = read_grasp_list(path)
    base = Path(path).resolve().parent
    refs = {}
    for what, value in (('hand', grasp_list.hand.get('description', '')),
                        ('object', grasp_list.object.get('mesh', ''))):
        ref = Path(value)
        if not value:
            raise PlannerInputError(path, f'the list names no {what} file')
        refs[what] = ref if ref.is_absolute() else base / ref
    mesh = load_mesh(refs['object'], float(grasp_list.object.get('scale', 1.0)))
    return grasp_list, load_hand(refs['hand']), mesh


def output_path(path: str, suffix: str) -> str:
    """Return ``path`` if it ends in ``suffix``, else a PlannerInputError naming it."""
    if Path(path).suffix.lower() != suffix:
        raise PlannerInputError(path, f'output file must end in {suffix}')
    return path


def chosen_ranks(grasp_list: GraspList, top: int, rank: int | None) -> list[int]:
    """Return the ranks to draw: ``rank`` alone (checked), else the best ``top``."""
    known = [g.rank for g in grasp_list.grasps]
    if not known:
        raise PlannerInputError('grasp list', 'the list has no grasps')
    if rank is not None and rank not in known:
        raise PlannerInputError('--grasp', f'no grasp of rank {rank} (ranks 0 to '
                                f'{max(known)})')
    return [rank] if rank is not None else known[:top]
