"""ROS-style lint: flake8 at 99 columns and pep257 docstrings (ament_flake8/pep257 rules)."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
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


def test_core_never_imports_rclpy():
    for path in (ROOT / 'grasp_planner_ros' / 'core').glob('*.py'):
        text = path.read_text()
        assert 'import rclpy' not in text and 'from rclpy' not in text, path
