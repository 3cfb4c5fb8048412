"""ROS-style lint (flake8 at 99 columns, pep257 docstrings) and the import rules (layers)."""
import subprocess
import sys
from pathlib import Path

from .import_graph import circles, graph, layer_of, layer_violations, ros_imports

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / 'grasp_planner_ros'
SOURCES = ['grasp_planner_ros', 'test', 'tools', 'benchmarks', 'launch', 'setup.py']


def test_flake8():
    paths = [p for p in SOURCES if (ROOT / p).exists()]
    r = subprocess.run([sys.executable, '-m', 'flake8', '--max-line-length', '99', *paths],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_pep257():
    r = subprocess.run([sys.executable, '-m', 'pydocstyle', '--convention', 'pep257',
                        '--add-ignore', 'D105,D107', 'grasp_planner_ros', 'tools', 'launch'],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_core_jobs_and_batch_never_import_ros():
    assert ros_imports(PACKAGE, ('core', 'jobs', 'batch')) == []


def test_imports_run_one_way():
    edges = graph(PACKAGE)
    assert 'core.search.planner' in edges and 'ros.node.server' in edges  # the real package
    assert layer_violations(edges) == []
    assert circles(edges) == []


def test_every_module_has_a_layer():
    """A new subpackage must say where it stands (ALLOWED) before the rules see it."""
    unplaced = [m for m in graph(PACKAGE) if m != PACKAGE.name and layer_of(m) is None
                and m not in ('core', 'ros')]
    assert unplaced == []


def test_import_rules_catch_a_circle_and_an_upward_import(tmp_path):
    """The checker itself: a planted circle, an upward import and rclpy in core are found."""
    pkg = tmp_path / 'grasp_planner_ros'
    for folder in ('core/base', 'core/hand', 'core/search'):
        (pkg / folder).mkdir(parents=True)
        (pkg / folder / '__init__.py').write_text('')
    (pkg / '__init__.py').write_text('')
    (pkg / 'core' / '__init__.py').write_text('')
    (pkg / 'core/hand/model.py').write_text('from . import signs\n')
    (pkg / 'core/hand/signs.py').write_text('def f():\n    from .model import X\n')
    (pkg / 'core/base/errors.py').write_text('from ..search import planner\n')
    (pkg / 'core/search/planner.py').write_text('import rclpy\nfrom ..hand.model import X\n')
    edges = graph(pkg)
    assert circles(edges) == [['core.hand.model', 'core.hand.signs']]
    assert layer_violations(edges) == [  # the package, then its module
        'core.base.errors (core.base) imports core.search (core.search)',
        'core.base.errors (core.base) imports core.search.planner (core.search)']
    assert ros_imports(pkg, ('core',)) == ['grasp_planner_ros.core.search.planner imports rclpy']


def _layout_block() -> str:
    text = (ROOT / 'docs' / 'architecture.md').read_text()
    start = text.index('## Layout')
    return text[text.index('```', start) + 3:text.index('```', text.index('```', start) + 3)]


def test_architecture_layout_lists_every_module():
    """docs/architecture.md's Layout names each subpackage of core/ and ros/ and its modules.

    A subpackage's own subpackages (search's stages) by ``name/:``, their modules too.
    """
    block = _layout_block()
    sections: dict[str, str] = {}
    current = None
    for line in block.splitlines():
        head = line.split()[0] if line.strip() else ''
        if line.startswith('  ') and not line.startswith('   ') and head.endswith('/'):
            current = head.rstrip('/')
            sections[current] = line
        elif line.startswith('   ') and current:
            sections[current] += ' ' + line
        else:
            current = None
    missing = []
    for top in ('core', 'ros'):
        for folder in sorted(p for p in (PACKAGE / top).iterdir() if (p / '__init__.py').exists()):
            listed = sections.get(folder.name, '')
            if not listed:
                missing.append(f'{top}/{folder.name}/')
            words = listed.replace(',', ' ').split()
            for sub in sorted(p for p in folder.iterdir() if (p / '__init__.py').exists()):
                if f'{sub.name}/:' not in words:  # a stage of the layer: 'name/:' and its modules
                    missing.append(f'{top}/{folder.name}/{sub.name}/')
            for module in sorted(folder.rglob('*.py')):
                if not module.stem.startswith('__') and module.stem not in words:
                    missing.append(f'{top}/{folder.name}/{module.relative_to(folder)}')
    for folder in ('jobs', 'batch', 'cli'):
        for module in sorted((PACKAGE / folder).glob('*.py')):
            if not module.stem.startswith('__') and module.stem not in block:
                missing.append(f'{folder}/{module.name}')
    assert missing == [], 'docs/architecture.md Layout lacks ' + ', '.join(missing)
