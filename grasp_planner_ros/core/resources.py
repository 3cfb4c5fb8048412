"""Where the shipped hands, arms and objects live, and name-or-path resolution."""
from __future__ import annotations

from pathlib import Path

RESOURCES = Path(__file__).resolve().parents[1] / 'resources'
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
