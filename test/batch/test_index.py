"""The batch index: last entry wins, a line cut by a crash is skipped and never spoils the next."""
from __future__ import annotations

import json

from grasp_planner_ros.batch import index


def _entry(obj: str, status: str = 'done', **more) -> dict:
    return {'hand': 'sah_right', 'object': obj, 'status': status, 'list': f'sah_right/{obj}.json',
            **more}


def test_last_entry_wins_and_done_needs_the_list_file(tmp_path):
    index.append_entry(tmp_path, _entry('a', 'failed', error='boom'))
    index.append_entry(tmp_path, _entry('a'))
    index.append_entry(tmp_path, _entry('b'))
    entries = index.read_index(tmp_path)
    assert entries[('sah_right', 'a')]['status'] == 'done' and len(entries) == 2
    assert not index.is_done(tmp_path, entries[('sah_right', 'a')])  # no list file yet
    (tmp_path / 'sah_right').mkdir()
    (tmp_path / 'sah_right' / 'a.json').write_text('{}')
    assert index.is_done(tmp_path, entries[('sah_right', 'a')])
    assert not index.is_done(tmp_path, None)


def test_a_cut_line_is_skipped_and_the_next_entry_stays_readable(tmp_path):
    index.append_entry(tmp_path, _entry('a'))
    line = json.dumps(_entry('b'))
    with open(tmp_path / index.INDEX, 'a') as f:
        f.write(line[:len(line) // 2])  # a crash in the middle of a write
    assert set(index.read_index(tmp_path)) == {('sah_right', 'a')}
    index.append_entry(tmp_path, _entry('c'))
    assert set(index.read_index(tmp_path)) == {('sah_right', 'a'), ('sah_right', 'c')}
    lines = (tmp_path / index.INDEX).read_text().splitlines()
    assert len(lines) == 3 and json.loads(lines[2])['object'] == 'c'


def test_lines_that_are_not_entries_are_ignored(tmp_path):
    (tmp_path / index.INDEX).write_text('[1]\n{"hand": "h", "object": "o", "status": "odd"}\n'
                                        '\x00\x01\n')
    assert index.read_index(tmp_path) == {}
    assert index.read_index(tmp_path / 'missing') == {}
