"""The manual stays a manual: commands that parse, links that resolve, no history, figures.

README.md and docs/*.md are read as a user reads them. Every ``grasp-planner`` command in
their ``sh`` and ``console`` blocks is parsed by the CLI's own parser; every ``ros2``
command by the real ros2cli parser (test set-up), the values of ``service call`` and
``action send_goal`` filled into the real request types, and ``ros2 launch`` asked for
its declared arguments (``--show-args``). Relative links and their anchors must exist,
no text may speak of the project's development (session or issue numbers), and the
README's headline figures must be the ones docs/benchmarks.md reports.
"""
from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from grasp_planner_ros.cli import parser as cli_parser

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
README = ROOT / 'README.md'
PAGES = [README, ROOT / 'CHANGELOG.md', *sorted((ROOT / 'docs').glob('*.md'))]
HISTORY = re.compile(r'\b(sessions?|issues?)\s+#?\d+', re.I)
LINK = re.compile(r'!?\[[^\]]*\]\(([^)\s]+)\)')
BLOCK = re.compile(r'^```(\w*)\n(.*?)^```', re.M | re.S)


def commands(path: Path, program: str) -> list[list[str]]:
    """Each ``program`` command line of the sh / console blocks of ``path``, split.

    Backslash continuations are joined, a ``$`` prompt and ``.venv/bin/`` are dropped,
    ``# comments`` are cut (shlex), lines of output are skipped.
    """
    found = []
    for kind, body in BLOCK.findall(path.read_text()):
        if kind not in ('sh', 'console'):
            continue
        for line in body.replace('\\\n', ' ').splitlines():
            line = line.strip()
            if kind == 'console':
                if not line.startswith('$ '):
                    continue
                line = line[2:]
            words = shlex.split(line, comments=True)
            if words and words[0].removeprefix('.venv/bin/') == program:
                found.append(words[1:])
    return found


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r'[^\w\- ]', '', heading.strip().lower())
    return text.replace(' ', '-')


def anchors(path: Path) -> set[str]:
    """The anchors of every heading of a markdown file (outside code blocks)."""
    text = BLOCK.sub('', path.read_text())
    return {slug(m.group(1)) for m in re.finditer(r'^#+\s+(.*)$', text, re.M)}


def link_problems(path: Path) -> list[str]:
    """Relative links of ``path`` whose file or anchor does not exist."""
    problems = []
    for target in LINK.findall(BLOCK.sub('', path.read_text())):
        if re.match(r'[a-z]+:', target):  # https:, mailto: ...
            continue
        file, _, anchor = target.partition('#')
        dest = (path.parent / file).resolve() if file else path
        if not dest.exists():
            problems.append(f'{path.name}: {target}: no such file')
        elif anchor and dest.suffix == '.md' and anchor not in anchors(dest):
            problems.append(f'{path.name}: {target}: no such heading')
    return problems


def history_lines(path: Path) -> list[str]:
    """Lines of ``path`` that name a session or an issue by number."""
    return [f'{path.name}:{n}: {line.strip()}'
            for n, line in enumerate(path.read_text().splitlines(), 1) if HISTORY.search(line)]


def test_readme_is_short_and_names_every_interface_in_full():
    text = README.read_text()
    assert len(text.splitlines()) <= 150
    server = (ROOT / 'grasp_planner_ros/ros/node/server.py').read_text()
    topics = (ROOT / 'grasp_planner_ros/ros/node/topics.py').read_text()
    found = re.findall(r"create_service\((\w+), '~/(\w+)'", server)
    found += re.findall(r"ActionServer\(node, (\w+), '~/(\w+)'", server)
    found += re.findall(r"create_publisher\((\w+), '~/(\w+)'", topics)
    assert len(found) >= 10, found  # the node's 2 services, 1 action, 7 topics
    for kind, name in found:
        assert f'`/grasp_planner/{name}`' in text, name
        assert f'/{kind}`' in text, kind
    for part in ('## Install', '## Run the node', '## Use it from your stack', 'rosdep install',
                 'colcon build', 'ros2 service call', 'ros2 action send_goal', 'import rclpy',
                 'to_moveit_grasps', 'LICENSE', 'CITATION.cff', 'docs/benchmarks.md'):
        assert part in text, part


def test_cli_commands_in_the_docs_parse():
    parser, _ = cli_parser()
    lines = [(page, words) for page in PAGES for words in commands(page, 'grasp-planner')]
    assert len([1 for page, _ in lines if page == README]) >= 5
    for page, words in lines:
        try:
            parser.parse_args(words)
        except SystemExit as exc:
            pytest.fail(f'{page.name}: grasp-planner {" ".join(words)}: exit {exc.code}')


PARSE_ROS2 = '''
import argparse, sys
from ros2cli.command import add_subparsers_on_demand
sys.argv = ['ros2', *sys.argv[1:]]
parser = argparse.ArgumentParser(prog='ros2')
add_subparsers_on_demand(parser, 'ros2', '_command', 'ros2cli.command', required=True,
                         argv=sys.argv[1:])
args = parser.parse_args(sys.argv[1:])
verb = ' '.join(sys.argv[1:3])
if verb in ('service call', 'action send_goal'):
    import yaml
    from rosidl_runtime_py import set_message_fields
    from rosidl_runtime_py.utilities import get_action, get_service
    if verb == 'service call':
        message = get_service(args.service_type).Request()
        values = args.values
    else:
        message = get_action(args.action_type).Goal()
        values = args.goal
    set_message_fields(message, yaml.safe_load(values))
print('parsed')
'''


def test_ros2_commands_in_the_docs_parse():
    lines = [(page, words) for page in PAGES for words in commands(page, 'ros2')]
    assert len([1 for page, _ in lines if page == README]) >= 3
    for page, words in lines:
        done = subprocess.run([sys.executable, '-c', PARSE_ROS2, *words], capture_output=True,
                              text=True, timeout=120)
        assert done.returncode == 0 and 'parsed' in done.stdout, \
            f'{page.name}: ros2 {shlex.join(words)}:\n{done.stdout}{done.stderr}'


def test_ros2_launch_lines_name_declared_arguments():
    lines = [words for page in PAGES for words in commands(page, 'ros2') if words[0] == 'launch']
    assert lines
    for words in lines:
        shown = subprocess.run([str(BIN / 'ros2'), 'launch', *words[1:3], '--show-args'],
                               capture_output=True, text=True, timeout=120)
        assert shown.returncode == 0, shown.stdout + shown.stderr
        for arg in words[3:]:
            name = arg.split(':=')[0]
            assert f"'{name}'" in shown.stdout, (name, shown.stdout)


def test_relative_links_resolve():
    problems = [p for page in PAGES for p in link_problems(page)]
    assert problems == []


def test_no_development_history_in_the_docs():
    assert [line for page in PAGES for line in history_lines(page)] == []


def test_no_development_history_in_the_code():
    """Code, tests, benchmarks and tools speak of the software, not of its making."""
    sources = [p for folder in ('grasp_planner_ros', 'test', 'benchmarks', 'tools', 'launch',
                                'config', 'msg_defs')
               for p in sorted((ROOT / folder).rglob('*'))
               if p.suffix in ('.py', '.cpp', '.yaml', '.msg', '.srv', '.action', '.sh', '.txt')
               and p != Path(__file__).resolve()]
    sources += [ROOT / 'Makefile', ROOT / 'setup.py', ROOT / 'package.xml']
    assert len(sources) > 100
    assert [line for path in sources for line in history_lines(path)] == []


def test_readme_figures_are_in_benchmarks():
    text = README.read_text()
    table = text[text.index('## Figures'):]
    table = table[:table.index('\n\n', table.index('|'))]
    rows = [r.split('|')[2] for r in table.splitlines() if r.startswith('| ') and '---' not in r]
    rows = rows[1:]  # the header
    assert len(rows) >= 4
    bench = (ROOT / 'docs' / 'benchmarks.md').read_text().splitlines()
    for figure in rows:
        numbers = re.findall(r'\d+(?:\.\d+)?', figure)
        assert numbers, figure
        assert any(all(re.search(rf'(?<![\d.]){re.escape(n)}(?![\d]|\.\d)', line)
                       for n in numbers) for line in bench), \
            f'no line of benchmarks.md holds {" and ".join(numbers)} ({figure.strip()})'


def test_the_checks_catch_what_they_are_for(tmp_path):
    """A planted history line, a broken link and a bad command are each found."""
    page = tmp_path / 'page.md'
    page.write_text('# Title\n\nAs measured in session 12.\n\n[x](missing.md) [y](#title)'
                    ' [z](#nothing)\n\n```sh\ngrasp-planner plan --no-such-option\n'
                    'ros2 topic echo --once /a\n```\n')
    assert len(history_lines(page)) == 1
    assert link_problems(page) == ['page.md: missing.md: no such file',
                                   'page.md: #nothing: no such heading']
    assert commands(page, 'grasp-planner') == [['plan', '--no-such-option']]
    with pytest.raises(SystemExit):
        cli_parser()[0].parse_args(['plan', '--no-such-option'])
    bad = subprocess.run([sys.executable, '-c', PARSE_ROS2, 'service', 'call', '/x',
                          'grasp_planner_interfaces/srv/GetGrasps', '{no_such_field: 1}'],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0
