"""Where a benchmark ran: CPU model, core count, date and commit, for its report.

Figures of this project are compared only within one run on one machine, so every
benchmark prints this line above its tables (docs/benchmarks.md quotes it with them).
"""
from __future__ import annotations

import datetime
import os
import platform
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cpu_model() -> str:
    """The CPU's model name as /proc/cpuinfo gives it (platform.processor() elsewhere)."""
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or 'unknown CPU'


def commit(tree: Path = ROOT) -> str:
    """The short commit of ``tree`` (with ``+changes`` when its files differ from it)."""
    def git(*args: str) -> str:
        return subprocess.run(['git', '-C', str(tree), *args], capture_output=True,
                              text=True, check=False).stdout.strip()
    head = git('rev-parse', '--short', 'HEAD') or 'no git'
    return head + ('+changes' if git('status', '--porcelain', '--untracked-files=no')
                   else '')


def machine() -> dict:
    """The facts a figure needs beside it: CPU, cores, date (UTC) and commit."""
    return {'cpu': cpu_model(), 'cores': os.cpu_count() or 0,
            'date': datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M'),
            'commit': commit()}


def machine_line() -> str:
    """One markdown line: ``Measured on: AMD EPYC, 2 cores, 2026-12-23 17:40 UTC, a4e316e``."""
    m = machine()
    return f"Measured on: {m['cpu']}, {m['cores']} cores, {m['date']} UTC, commit {m['commit']}"
