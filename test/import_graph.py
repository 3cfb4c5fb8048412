"""The package's import graph read with ``ast``: which module imports which, and the rules.

Every import counts: at module level, in functions (the lazy imports of the CLI and of
the heavy commands) and under ``TYPE_CHECKING``, since each is a dependency the layout
has to carry. Relative imports are resolved against the importing module's package.
"""
from __future__ import annotations

import ast
from pathlib import Path

# Who may import whom, by subpackage (a module may always import its own subpackage).
# The order of the paper's pipeline, bottom up; test_lint.py checks every import against
# it, and each subpackage's __init__ docstring says the same.
ALLOWED = {
    'core.base': set(),
    'core.lists': {'core.base'},
    'core.hand': {'core.base'},
    'core.objects': {'core.base'},
    'core.quality': {'core.base', 'core.hand'},
    'core.physics': {'core.base', 'core.lists', 'core.hand', 'core.objects'},
    'core.search': {'core.base', 'core.lists', 'core.hand', 'core.objects', 'core.quality',
                    'core.physics'},
    'core.selection': {'core.base', 'core.lists', 'core.hand', 'core.objects',
                       'core.quality', 'core.search'},
    'core.pictures': {'core.base', 'core.lists', 'core.hand', 'core.objects', 'core.search'},
    'core.picking': {'core.base', 'core.lists', 'core.hand', 'core.objects', 'core.quality',
                     'core.physics', 'core.search', 'core.selection', 'core.pictures'},
    'jobs': {'core'},
    'batch': {'core'},
    'ros.messages': {'core'},
    'ros.bags': set(),
    'ros.clients': set(),
    'ros.node': {'core', 'jobs', 'batch', 'ros.messages', 'ros.bags'},
    'cli': {'core', 'batch', 'ros.bags'},
}
ROS_ONLY = ('rclpy', 'rcl_interfaces', 'grasp_planner_interfaces', 'builtin_interfaces',
            'std_msgs', 'geometry_msgs', 'sensor_msgs', 'visualization_msgs',
            'lifecycle_msgs', 'trajectory_msgs', 'moveit_msgs')


def module_name(path: Path, root: Path) -> str:
    """Dotted name of the module at ``path`` (``root``: the folder holding the package)."""
    parts = list(path.relative_to(root).with_suffix('').parts)
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def imports(path: Path, root: Path) -> set[str]:
    """Every module (or package) that the module at ``path`` imports, absolute names."""
    name = module_name(path, root)
    package = name.split('.') if path.name == '__init__.py' else name.split('.')[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                target = '.'.join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ''
            found.add(target)
            found.update(f'{target}.{a.name}' for a in node.names)  # modules by name
    return found


def graph(package: Path) -> dict[str, set[str]]:
    """Module -> the package's own modules it imports (names without the package prefix)."""
    root = package.parent
    modules = {module_name(p, root): p for p in package.rglob('*.py')}
    prefix = package.name + '.'
    out = {}
    for name, path in modules.items():
        own = {m for m in imports(path, root) if m in modules and m != name}
        out[name.removeprefix(prefix)] = {m.removeprefix(prefix) for m in own}
    return out


def layer_of(module: str) -> str | None:
    """The ALLOWED key a module belongs to (its longest prefix), or None."""
    keys = [k for k in ALLOWED if module == k or module.startswith(k + '.')]
    return max(keys, key=len) if keys else None


def layer_violations(edges: dict[str, set[str]]) -> list[str]:
    """'a imports b' for every import that ALLOWED does not permit."""
    bad = []
    for src, targets in sorted(edges.items()):
        mine = layer_of(src)
        if mine is None:
            continue
        for dst in sorted(targets):
            theirs = layer_of(dst)
            if theirs is None or theirs == mine:
                continue
            if not any(theirs == a or theirs.startswith(a + '.') for a in ALLOWED[mine]):
                bad.append(f'{src} ({mine}) imports {dst} ({theirs})')
    return bad


def circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The import circles: strongly connected sets of two or more modules (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def ros_imports(package: Path, below: tuple[str, ...]) -> list[str]:
    """'module imports rclpy' for each module of the ``below`` subpackages importing ROS."""
    root = package.parent
    bad = []
    for sub in below:
        for path in sorted((package / sub).rglob('*.py')):
            for m in sorted(imports(path, root)):
                if m.split('.')[0] in ROS_ONLY:
                    bad.append(f'{module_name(path, root)} imports {m}')
    return bad
