#!/usr/bin/env python3
"""Draw docs/images/architecture.png: the package's layers and who imports whom.

Read from the package itself (test/import_graph.py, the graph the lint test checks):
one box per subpackage, placed by layer, bottom up, and one arrow per import between
subpackages that no longer path already implies (the transitive reduction), so the
picture stays readable and still shows every dependency. Run from anywhere:
``.venv/bin/python tools/draw_architecture.py [-o PNG]``.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import networkx as nx  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from test.import_graph import graph, layer_of  # noqa: E402

# Rows bottom up: each row's boxes, left to right (names as in ALLOWED).
ROWS = [
    ['core.base'],
    ['core.lists', 'core.hand', 'core.objects'],
    ['core.quality', 'core.physics'],
    ['core.search'],
    ['core.selection', 'core.pictures'],
    ['core.picking'],
    ['jobs', 'batch', 'ros.messages', 'ros.bags', 'ros.clients'],
    ['ros.node', 'cli'],
]
COLOURS = {'core': '#dbe9f6', 'jobs': '#e6f2dc', 'batch': '#e6f2dc', 'ros': '#fbe3d4',
           'cli': '#eeeeee'}


def layer_graph() -> nx.DiGraph:
    """Subpackage -> subpackage imports of the package, transitively reduced."""
    edges = graph(ROOT / 'grasp_planner_ros')
    g = nx.DiGraph()
    g.add_nodes_from(name for row in ROWS for name in row)
    for src, targets in edges.items():
        for dst in targets:
            a, b = layer_of(src), layer_of(dst)
            if a and b and a != b:
                g.add_edge(a, b)
    unknown = set(g) - {name for row in ROWS for name in row}
    if unknown:
        raise SystemExit(f'draw_architecture: place {sorted(unknown)} in ROWS')
    return nx.transitive_reduction(g)


def modules_of(layer: str) -> list[str]:
    """Return the module names (last part) of one subpackage, for its box."""
    folder = ROOT / 'grasp_planner_ros' / layer.replace('.', '/')
    return sorted(p.stem for p in folder.glob('*.py') if not p.stem.startswith('__'))


def draw(out: Path) -> None:
    """Write the picture to ``out`` (PNG)."""
    g = layer_graph()
    pos = {}
    for y, row in enumerate(ROWS):
        for x, name in enumerate(row):
            pos[name] = ((x + 0.5) * 10.0 / len(row), y * 1.6)
    fig, ax = plt.subplots(figsize=(13, 10))
    for a, b in g.edges:
        (x0, y0), (x1, y1) = pos[a], pos[b]
        ax.annotate('', xy=(x1, y1 + 0.45), xytext=(x0, y0 - 0.45),
                    arrowprops={'arrowstyle': '->', 'color': '#777777', 'lw': 1.0,
                                'shrinkA': 0, 'shrinkB': 0,
                                'connectionstyle': 'arc3,rad=0.05'})
    for name, (x, y) in pos.items():
        mods = modules_of(name)
        lines = [', '.join(mods[i:i + 4]) for i in range(0, len(mods), 4)]
        ax.text(x, y, f'{name}\n' + '\n'.join(lines), ha='center', va='center', fontsize=8,
                bbox={'boxstyle': 'round,pad=0.4', 'fc': COLOURS[name.split('.')[0]],
                      'ec': '#555555'})
    ax.set_xlim(-0.5, 10.5)
    ax.set_ylim(-0.9, 1.6 * (len(ROWS) - 1) + 0.9)
    ax.axis('off')
    ax.set_title('grasp_planner_ros: subpackages bottom up; an arrow a -> b: a imports b '
                 '(implied arrows left out)', fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    print(f'wrote {out} ({g.number_of_edges()} arrows)')


def main() -> None:
    """Parse the output path and draw."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--output', '-o', default=str(ROOT / 'docs/images/architecture.png'))
    draw(Path(parser.parse_args().output))


if __name__ == '__main__':
    main()
