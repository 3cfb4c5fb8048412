"""Modules imported when first used, not when the planner is imported.

trimesh (with networkx under it), scipy.spatial, scipy.optimize and scipy.ndimage cost
about a second to import; a command that answers from the cache, prints its help or
only reads a list never touches them. ``lazy_module`` is the recipe of the Python
documentation (importlib.util.LazyLoader): the module object is registered at once and
executed on its first attribute access, so the code that uses it reads as with a plain
import. Python 3.11 does not guard that first access against two threads at once: a
multi-threaded process (the node) calls ``import_now`` before its threads start.
"""
from __future__ import annotations

import importlib.util
import sys
import threading
from types import ModuleType

_lock = threading.Lock()
_pending: list[ModuleType] = []  # lazy modules not yet known to be loaded


def lazy_module(name: str) -> ModuleType:
    """Return module ``name``, imported on its first attribute access.

    An already imported module is returned as it is. A missing module raises
    ModuleNotFoundError here, not at first use: an absent dependency is still named at
    start-up. The parent package (``scipy`` of ``scipy.spatial``) is imported at once.
    """
    with _lock:
        if name in sys.modules:
            return sys.modules[name]
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            raise ModuleNotFoundError(f'No module named {name!r}', name=name)
        loader = importlib.util.LazyLoader(spec.loader)
        spec.loader = loader
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        loader.exec_module(module)
        parent, _, child = name.rpartition('.')
        if parent:
            setattr(sys.modules[parent], child, module)
        _pending.append(module)
        return module


def import_now() -> None:
    """Import every lazy module now (one attribute access each), in this thread."""
    with _lock:
        while _pending:
            getattr(_pending.pop(), '__name__')
