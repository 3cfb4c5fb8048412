"""Where the shipped hands, arms and objects live, and name-or-path resolution."""
from __future__ import annotations

from pathlib import Path

RESOURCES = Path(__file__).resolve().parents[2] / 'resources'
SHIPPED_HANDS = RESOURCES / 'hands'
SHIPPED_ARMS = RESOURCES / 'arms'
SHIPPED_OBJECTS = RESOURCES / 'objects'


def resolve_shipped(folder: Path, path: str | Path) -> Path:
    """``folder/<name>/<name>.yaml`` when ``path`` is a bare shipped name, else the path."""
    text = str(path)
    shipped = folder / text / f'{text}.yaml'
    if '/' not in text and not text.endswith(('.yaml', '.yml')) and shipped.is_file():
        return shipped
    return Path(text)


def resolve_object(path: str | Path) -> Path:
    """Resolve a mesh path as given, else a shipped object by file name ('mug.obj') or name.

    ``mug`` resolves to the shipped ``mug.obj`` when no file ``mug`` exists; the node's
    catalogue and the command line accept the same names.
    """
    given = Path(path).expanduser()
    if given.is_absolute() or given.is_file():
        return given
    if (SHIPPED_OBJECTS / given).is_file():
        return SHIPPED_OBJECTS / given
    if '/' not in str(path):
        matches = sorted(SHIPPED_OBJECTS.glob(f'{given.name}.*'))
        if len(matches) == 1:
            return matches[0]
    return given
