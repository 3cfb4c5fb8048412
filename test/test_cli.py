"""The grasp-planner command line, run as a real subprocess."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

from .conftest import SHARED_OBJECTS, SHIPPED_OBJECTS

HORSE = str(SHARED_OBJECTS / 'horse.off')


def run(*args, cwd=None):
    return subprocess.run([sys.executable, '-m', 'grasp_planner_ros.cli', *args],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


def test_plan_show_and_cache(tmp_path):
    cache = tmp_path / 'cache'
    out = tmp_path / 'list.json'
    args = ['plan', '--hand', 'sah_right', '--object', HORSE, '--positions', '30',
            '--orientations', '30', '--cache-dir', str(cache), '-o', str(out)]
    first = run(*args)
    assert first.returncode == 0, first.stderr
    assert 'frames tried:' in first.stdout and 'force closure:' in first.stdout
    assert 'object: 1 shell(s), watertight, ' in first.stdout  # the mesh report
    assert 'frame/s' in first.stderr or '%' in first.stderr  # progress bar
    doc = json.loads(out.read_text())
    assert doc['grasps'] and doc['stats']['cached'] is False
    entries = list(cache.glob('*.json'))
    assert len(entries) == 1
    second = run(*args)
    assert second.returncode == 0 and 'loaded from cache' in second.stdout
    assert json.loads(out.read_text())['grasps'] == doc['grasps']
    changed = run(*args[:-2], '--friction', '0.4', '-o', str(out))
    assert 'loaded from cache' not in changed.stdout
    assert len(list(cache.glob('*.json'))) == 2
    shown = run('show', str(out), '--top', '3')
    assert shown.returncode == 0
    assert len([line for line in shown.stdout.splitlines() if line.strip()[:1].isdigit()]) == 3


def test_two_workers_give_the_same_list(tmp_path):
    lists = []
    for workers in ('1', '2'):
        out = tmp_path / f'w{workers}.json'
        r = run('plan', '--hand', 'tri_finger', '--object', HORSE, '--positions', '30',
                '--orientations', '30', '--workers', workers, '--no-cache', '--no-progress',
                '-o', str(out))
        assert r.returncode == 0, r.stderr
        lists.append(json.loads(out.read_text())['grasps'])
    assert lists[0] == lists[1] and lists[0]


def _bad_cases(tmp: Path):
    (tmp / 'empty.off').write_text('OFF\n0 0 0\n')
    (tmp / 'nan.off').write_text('OFF\n3 1 0\n0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n')
    (tmp / 'broken.yaml').write_text('name: [unclosed\n')
    good_hand = Path(__file__).resolve().parents[1] / 'grasp_planner_ros' / 'resources' / \
        'hands' / 'sah_right'
    (tmp / 'nolink.yaml').write_text((good_hand / 'sah_right.yaml').read_text()
                                     .replace('sah_right.urdf', str(good_hand / 'sah_right.urdf'))
                                     .replace('tip_link: ring_tip', 'tip_link: ring_x'))
    return [
        (['--object', str(tmp / 'missing.stl')], 'mesh file not found'),
        (['--object', str(tmp / 'empty.off')], 'no triangles'),
        (['--object', str(tmp / 'nan.off')], 'NaN'),
        (['--hand', str(tmp / 'broken.yaml')], 'malformed YAML'),
        (['--hand', str(tmp / 'nolink.yaml')], "'ring_x' is not a link"),
        (['--object', str(SHARED_OBJECTS / 'bottle.off')], 'millimetres'),
        (['--positions', '0'], 'must be a positive integer'),
        (['--orientations', '-3'], 'must be a positive integer'),
        (['--friction', '0.9'], 'friction'),
        (['--contact-model', 'voxels'], 'contact-model'),
    ]


@pytest.mark.parametrize('case', range(10))
def test_bad_input_one_line_no_traceback_no_cache(tmp_path, case):
    override, message = _bad_cases(tmp_path)[case]
    base = {'--hand': 'sah_right', '--object': HORSE, '--positions': '10',
            '--orientations': '10'}
    for key, value in zip(override[::2], override[1::2]):
        base[key] = value
    args = [x for kv in base.items() for x in kv]
    cache = tmp_path / 'cache'
    r = run('plan', *args, '--cache-dir', str(cache), '-o', str(tmp_path / 'o.json'))
    assert r.returncode == 2  # the promised status of a user error
    assert 'Traceback' not in r.stderr
    errors = [line for line in r.stderr.splitlines() if 'error' in line]
    assert len(errors) == 1 and message in errors[0], r.stderr
    assert not (tmp_path / 'o.json').exists()
    assert not cache.exists() or not list(cache.glob('*.json'))


def test_millimetre_mesh_warns(tmp_path):
    import trimesh
    trimesh.creation.box((60.0, 40.0, 80.0)).export(tmp_path / 'mm.stl')
    r = run('plan', '--hand', 'sah_right', '--object', str(tmp_path / 'mm.stl'), '--positions',
            '5', '--orientations', '5', '--no-cache', '--no-progress', '-o',
            str(tmp_path / 'o.json'))
    assert 'warning' in r.stderr and 'millimetres' in r.stderr


def test_render_export_and_figures(tmp_path):
    out = tmp_path / 'mug.json'
    planned = run('plan', '--hand', 'tri_finger', '--object', str(SHIPPED_OBJECTS / 'mug.obj'),
                  '--positions', '20', '--orientations', '30', '--no-cache', '--no-progress',
                  '-o', str(out))
    assert planned.returncode == 0, planned.stderr
    png = tmp_path / 'grid.png'
    rendered = run('render', str(out), '--top', '2', '--size', '640', '480', '-o', str(png))
    assert rendered.returncode == 0, rendered.stderr
    assert Image.open(png).size == (640, 480)
    glb = tmp_path / 'g.glb'
    exported = run('export', str(out), '--grasp', '0', '-o', str(glb))
    assert exported.returncode == 0, exported.stderr
    assert len(trimesh.load(glb).geometry) > 3
    for args in (['render-curvature', HORSE], ['render-workspace', 'tri_finger',
                                               '--cache-dir', str(tmp_path / 'c')]):
        fig = tmp_path / f'{args[0]}.png'
        done = run(*args, '--size', '300', '200', '-o', str(fig))
        assert done.returncode == 0, done.stderr
        assert Image.open(fig).size == (300, 200)
    bad_rank = run('render', str(out), '--grasp', '100000', '-o', str(tmp_path / 'b.png'))
    assert bad_rank.returncode == 2 and 'no grasp of rank 100000' in bad_rank.stderr
    tiny = run('render', str(out), '--size', '10', '10', '-o', str(tmp_path / 'b.png'))
    assert tiny.returncode == 2 and 'at least 64 x 64 pixels' in tiny.stderr
    assert 'Traceback' not in tiny.stderr
    bad_suffix = run('export', str(out), '-o', str(tmp_path / 'b.png'))
    assert bad_suffix.returncode == 2 and 'must end in .glb' in bad_suffix.stderr
    assert 'Traceback' not in bad_rank.stderr + bad_suffix.stderr
    assert not (tmp_path / 'b.png').exists()


def test_hand_report_and_picture(tmp_path):
    png = tmp_path / 'allegro.png'
    r = run('hand', 'allegro_right', '--cache-dir', str(tmp_path / 'cache'), '-o', str(png))
    assert r.returncode == 0, r.stderr
    assert 'hand allegro_right: 4 fingers, 16 movable joints' in r.stdout
    assert r.stdout.count('tip model: sphere r = 12.00 mm') == 4
    assert 'joint joint_13.0' in r.stdout and 'closes +' in r.stdout
    plain = tmp_path / 'plain.png'  # the same view without the tip models
    assert run('render-workspace', 'allegro_right', '--cache-dir', str(tmp_path / 'cache'),
               '-o', str(plain)).returncode == 0

    def red(path):
        return sum(1 for p in Image.open(path).convert('RGB').getdata()
                   if p[0] > 150 and p[1] < 80 and p[2] < 80)
    assert Image.open(png).size == (1000, 800)
    assert red(png) > red(plain) + 200  # the tip spheres are drawn in red
    bad = tmp_path / 'bad.yaml'
    bad.write_text((Path(__file__).parents[1] / 'grasp_planner_ros/resources/hands/sah_right/'
                    'sah_right.yaml').read_text().replace('urdf: sah_right.urdf',
                                                          'urdf: package://no_such_pkg/h.urdf'))
    r = run('hand', str(bad))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "package 'no_such_pkg'" in r.stderr and 'Traceback' not in r.stderr


def test_hand_picture_draws_the_closing_sweeps_of_one_motor_fingers(tmp_path, shared_cache):
    png = tmp_path / 'ability.png'
    r = run('hand', 'ability_right', '--cache-dir', str(shared_cache), '-o', str(png))
    assert r.returncode == 0, r.stderr
    assert r.stdout.count('contacts: closing sweep') == 5
    image = np.asarray(Image.open(png).convert('RGB')).astype(int)
    assert image.shape == (800, 2000, 3)  # a second view beside the workspaces
    sweeps = image[:, 1000:]
    r, g, b = sweeps[..., 0], sweeps[..., 1], sweeps[..., 2]
    orange = (r - b > 80) & (r > g + 30)  # the index finger's colour, shaded and blended
    green = (g - r > 30) & (g - b > 30)   # the middle finger's
    assert orange.sum() > 500 and green.sum() > 500


def test_validate_replays_grasps_and_stores_results(tmp_path, shared_cache):
    listed = tmp_path / 'list.json'  # the session's cache: the mug's convex parts
    r = run('plan', '--hand', 'allegro_right', '--object', 'mug', '--positions', '15',
            '--orientations', '72', '--cache-dir', str(shared_cache), '-o', str(listed))
    assert r.returncode == 0, r.stderr  # a shipped object by its bare name
    out = tmp_path / 'validated.json'
    r = run('validate', str(listed), '--top', '3', '--cache-dir', str(shared_cache),
            '-o', str(out))
    assert r.returncode == 0, r.stderr
    assert 'grasps hold' in r.stdout and 'grasps/s' in r.stdout
    doc = json.loads(out.read_text())
    validated = [g.get('physics') is not None for g in doc['grasps'][:4]]
    assert validated == [True, True, True, False]
    assert doc['stats']['physics']['validated'] == 3
    assert 'physics' not in json.loads(listed.read_text())['stats']  # -o leaves the input


def test_pick_sim_lifts_the_box_and_reports_each_trial(tmp_path):
    listed, cache = tmp_path / 'list.json', str(tmp_path / 'cache')
    r = run('plan', '--hand', 'allegro_right', '--object', 'box', '--positions', '30',
            '--orientations', '40', '--cache-dir', cache, '-o', str(listed))
    assert r.returncode == 0, r.stderr
    strip, report = tmp_path / 'phases.png', tmp_path / 'trials.json'
    r = run('pick-sim', str(listed), '--trials', '2', '--seed', '4', '--cache-dir', cache,
            '--strip', str(strip), '--json', str(report))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert [line.split()[:2] for line in lines[:2]] == [['trial', '0'], ['trial', '1']]
    assert 'picked at the first try in 2 of 2 trials (100%)' in r.stdout
    assert 'trial/s' in r.stderr  # the progress bar
    doc = json.loads(report.read_text())
    assert doc['summary']['first_try'] == 2 and len(doc['trials']) == 2
    for trial in doc['trials']:
        assert trial['first_try'] and trial['outcomes'][0]['rise'] > 0.08
        assert abs(trial['rest_position'][2]) < 0.05  # on the table at z = 0
    with Image.open(strip) as image:  # pre-grasp, approach, close, lift, hold
        assert image.size == (5 * 320, 260)
        assert len(np.unique(np.asarray(image.convert('L')))) > 20  # a picture, not a blank
    bad = run('pick-sim', str(listed), '--plane', '1', '0', '0', '0', '--cache-dir', cache,
              '--json', str(tmp_path / 'bad.json'))
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert '--plane' in bad.stderr and 'face up' in bad.stderr
    assert not (tmp_path / 'bad.json').exists()


def test_select_prints_and_writes_what_a_script_executes(tmp_path):
    """select --json: the library's dict; --cloud: a PCD wall of points beside the box."""
    from pypcd4 import PointCloud

    from grasp_planner_ros.cli.arguments import list_parts
    from grasp_planner_ros.core.search.planner import hand_grasp_centre
    from grasp_planner_ros.core.selection.environment import Environment, Obstacle
    from grasp_planner_ros.core.selection.selector import GraspSelector
    listed, cache = tmp_path / 'list.json', str(tmp_path / 'cache')
    r = run('plan', '--hand', 'sah_right', '--object', 'box', '--positions', '25',
            '--orientations', '30', '--cache-dir', cache, '-o', str(listed))
    assert r.returncode == 0, r.stderr
    y, z = np.meshgrid(np.arange(-0.3, 0.3, 0.003), np.arange(0.0, 0.3, 0.003))
    wall = np.column_stack([np.full(y.size, 0.05), y.ravel(), z.ravel()]).astype(np.float32)
    PointCloud.from_xyz_points(wall).save(tmp_path / 'wall.pcd')
    pose = ['0', '0', '0.04', '0', '0', '0', '1']  # the 8 cm box on the table z = 0
    out = tmp_path / 'picks.json'
    r = run('select', str(listed), '--object-pose', *pose, '--plane', '0', '0', '1', '0',
            '--max', '50', '--json', str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    rows = [line.split() for line in r.stdout.splitlines()[2:] if line[:4].strip().isdigit()]
    assert [int(row[0]) for row in rows] == [g['rank'] for g in doc['grasps']] != []
    assert [row[-2] + ' ' + row[-1] if row[-2] in ('open', 'lesser') else row[-1]
            for row in rows] == [g['pre_grasp_opening'] for g in doc['grasps']]
    grasp_list, hand, mesh = list_parts(str(listed))
    selector = GraspSelector(hand, grasp_list, hand_grasp_centre(hand), 0.1, object_mesh=mesh)
    object_pose = np.eye(4)
    object_pose[2, 3] = 0.04
    table = Environment([Obstacle('plane', (0.0, 0.0, 1.0, 0.0))])
    assert json.loads(json.dumps(selector.select(object_pose, table, 50).to_dict())) == doc
    for g in doc['grasps']:
        n = len(g['joint_names'])
        assert len(g['pre_grasp_positions']) == len(g['grasp_positions']) == n
        assert len(g['squeeze_positions']) == n and g['palm_pose']['position'][2] > 0
    r = run('select', str(listed), '--object-pose', *pose, '--plane', '0', '0', '1', '0',
            '--max', '50', '--cloud', str(tmp_path / 'wall.pcd'), '--json', str(out))
    assert r.returncode == 0, r.stderr
    walled = json.loads(out.read_text())
    assert {g['rank'] for g in walled['grasps']} < {g['rank'] for g in doc['grasps']}
    assert all(g['palm_pose']['position'][0] < 0.05 for g in walled['grasps'])
    bad = run('select', str(listed), '--cloud', str(tmp_path / 'missing.pcd'))
    assert bad.returncode == 2 and 'missing.pcd' in bad.stderr and 'no such file' in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
    r = run('select', str(listed), '--object-pose', *pose, '--plane', '0', '0', '1', '0',
            '--max', '2', '--check-picks', '6', '--cache-dir', cache, '--json', str(out))
    assert r.returncode == 0, r.stderr
    checked = json.loads(out.read_text())
    assert 1 <= len(checked['grasps']) <= 2 and all(g['pick_checked'] for g in checked['grasps'])
    kept = [g['rank'] for g in checked['grasps']]  # the selection's, in its order
    assert [g['rank'] for g in doc['grasps'] if g['rank'] in kept] == kept
    assert len(kept) + checked['rejected'].get('failed_pick_check', 0) <= 6
    assert [line.split()[-1] for line in r.stdout.splitlines()[2:]
            if line[:4].strip().isdigit()] == ['checked'] * len(checked['grasps'])
    bad = run('select', str(listed), '--check-picks', '3')
    assert bad.returncode == 2 and '--check-picks' in bad.stderr and '--plane' in bad.stderr


def test_pick_sim_among_neighbours_reports_every_variant(tmp_path, shared_cache):
    listed = tmp_path / 'list.json'
    r = run('plan', '--hand', 'sah_right', '--object', 'mug', '--positions', '30',
            '--orientations', '40', '--cache-dir', str(shared_cache), '-o', str(listed))
    assert r.returncode == 0, r.stderr
    report = tmp_path / 'clutter.json'
    r = run('pick-sim', str(listed), '--neighbours', 'box', 'box', '--gap', '0.01', '0.03',
            '--trials', '1', '--seed', '1', '--cache-dir', str(shared_cache), '--json',
            str(report))
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith('trial   0  2 neighbours, gaps ')
    for variant in ('meshes', 'cloud', 'none'):
        assert f'{variant}: ' in r.stdout.splitlines()[0]
        assert any(line.strip().startswith(f'{variant}: picked at the first try in')
                   for line in r.stdout.splitlines())
    doc = json.loads(report.read_text())
    assert doc['neighbours'] == ['box', 'box'] and len(doc['trials']) == 1
    assert set(doc['summary']) == {'meshes', 'cloud', 'none'}


HEAVY = ('numpy', 'scipy', 'trimesh', 'networkx', 'pinocchio', 'coal', 'fcl', 'mujoco',
         'ray', 'rclpy', 'matplotlib', 'yaml')
IMPORTS = '''
import sys
from grasp_planner_ros import cli
try:
    code = cli.main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
print(code, sorted(m for m in sys.modules if m.split('.')[0] in {heavy}))
'''


@pytest.mark.parametrize('args', [['--help'], ['plan', '--help'], ['plan'],
                                  ['plan', '--hand', 'h', '--object', 'o', '--positions', '0',
                                   '-o', 'x.json'],
                                  ['render', 'list.json', '-o', 'x.jpg'], ['batch', '--help'],
                                  ['pick-sim', 'list.json', '--strip', 'x.jpg']],
                         ids=['help', 'plan-help', 'plan-missing', 'plan-zero', 'render-suffix',
                              'batch-help', 'pick-sim-suffix'])
def test_help_and_argument_errors_import_nothing_heavy(args, tmp_path):
    probe = subprocess.run([sys.executable, '-c', IMPORTS.format(heavy=set(HEAVY)), *args],
                           capture_output=True, text=True, cwd=tmp_path, timeout=120)
    code, loaded = probe.stdout.splitlines()[-1].split(' ', 1)
    assert code in ('0', '2'), probe.stdout + probe.stderr
    assert loaded == '[]', f'{args}: {loaded}'
    assert (code == '0') == ('--help' in args)


def test_plan_with_pick_checks_records_each_resting_pose(tmp_path, shared_cache):
    listed = tmp_path / 'box.json'
    bad = run('plan', '--hand', 'sah_right', '--object', 'box', '--pick-checks', '1',
              '-o', str(listed))
    assert bad.returncode == 2 and '--pick-checks' in bad.stderr and '--supports' in bad.stderr
    assert not listed.exists()
    r = run('plan', '--hand', 'sah_right', '--object', 'box', '--positions', '25',
            '--orientations', '30', '--supports', '1', '--pick-checks', '1',
            '--squeeze-force', '10', '--cache-dir', str(shared_cache), '-o', str(listed))
    assert r.returncode == 0, r.stderr
    assert 'resting poses with a pick tried in physics: 1 of 1' in r.stdout, r.stdout
    doc = json.loads(listed.read_text())
    (record,) = doc['stats']['support_picks']
    assert len(record['picked']) == 1 and doc['stats']['pick_checks'] == 1
    assert record['picked'][0] in {g['rank'] for g in doc['grasps']}


def test_a_table_press_needs_a_table_and_a_bound(tmp_path):
    listed = tmp_path / 'box.json'
    for extra, message in ((['--table-press', '0.01'], 'needs supports or a table'),
                           (['--supports', '1', '--table-press', '0.5'], 'must be in [0, 0.02]')):
        bad = run('plan', '--hand', 'sah_right', '--object', 'box', *extra, '-o', str(listed))
        assert bad.returncode == 2 and 'table_press' in bad.stderr and message in bad.stderr, \
            bad.stderr
        assert not listed.exists()


def test_plan_from_one_view_with_pick_checks_on_its_solid(tmp_path):
    """plan --cloud --pick-checks: picks tried on the solid standing on its table, answered first.

    The record's table normal is the cloud frame's up (the solid stands as it was seen), and
    the selection with that table answers a grasp that picked before any other.
    """
    from .core.objects.cloud_views import standing_cylinder, view_cloud, view_from
    eye = view_from(40.0, 30.0, 0.7, [0.0, 0.0, 0.06])
    np.save(tmp_path / 'can.npy', view_cloud(standing_cylinder(), eye, seed=2))
    view = [f'{v:.6f}' for v in eye]
    listed, cache = tmp_path / 'list.json', tmp_path / 'cache'
    common = ['plan', '--hand', 'sah_right', '--cloud', str(tmp_path / 'can.npy'), '--viewpoint',
              *view, '--positions', '25', '--orientations', '30', '--squeeze-force', '10',
              '--pick-checks', '1', '--cache-dir', str(cache), '-o', str(listed)]
    bad = run(*common)
    assert bad.returncode == 2 and '--pick-checks: with --cloud needs --support' in bad.stderr
    assert not listed.exists()
    r = run(*common, '--support', '0', '0', '1', '0')
    assert r.returncode == 0, r.stderr
    assert 'resting poses with a pick tried in physics: 1 of 1' in r.stdout, r.stdout
    doc = json.loads(listed.read_text())
    (record,) = doc['stats']['support_picks']
    assert np.allclose(record['up'], [0.0, 0.0, 1.0], atol=0.02) and record['settled']
    assert len(record['picked']) == 1 and doc['stats']['pick_checks'] == 1
    r = run('select', str(listed), '--plane', '0', '0', '1', '0', '--max', '1')
    assert r.returncode == 0, r.stderr
    ranks = [int(line.split()[0]) for line in r.stdout.splitlines() if line[:4].strip().isdigit()]
    assert ranks == record['picked'], (ranks, record)


def test_plan_from_one_view_then_select(tmp_path):
    """plan --cloud: a PLY of a can seen once; the list's solid is served like a mesh."""
    from .core.objects.cloud_views import standing_cylinder, view_cloud, view_from
    eye = view_from(40.0, 30.0, 0.7, [0.0, 0.0, 0.06])
    cloud = view_cloud(standing_cylinder(), eye, seed=2)
    trimesh.PointCloud(cloud).export(tmp_path / 'can.ply')
    listed, cache = tmp_path / 'list.json', tmp_path / 'cache'
    view = [f'{v:.6f}' for v in eye]
    r = run('plan', '--hand', 'sah_right', '--cloud', str(tmp_path / 'can.ply'), '--viewpoint',
            *view, '--support', '0', '0', '1', '0', '--positions', '30', '--orientations', '30',
            '--cache-dir', str(cache), '-o', str(listed))
    assert r.returncode == 0, r.stderr
    assert 'on the surface seen from the viewpoint' in r.stdout
    doc = json.loads(listed.read_text())
    solid = Path(doc['object']['mesh'])
    assert doc['grasps'] and solid.parent == cache / 'clouds' and solid.suffix == '.ply'
    r = run('select', str(listed), '--plane', '0', '0', '1', '0', '--max', '3')
    assert r.returncode == 0, r.stderr
    assert [line for line in r.stdout.splitlines() if line[:4].strip().isdigit()]
    np.save(tmp_path / 'few.npy', cloud[:50])
    for args, message in (
            (['--cloud', str(tmp_path / 'can.ply')], '--viewpoint: needed with --cloud'),
            (['--object', 'box', '--viewpoint', *view], '--viewpoint: only with --cloud'),
            (['--cloud', str(tmp_path / 'few.npy'), '--viewpoint', *view],
             'object cloud: 50 points, fewer than the 100')):
        bad = run('plan', '--hand', 'sah_right', *args, '--cache-dir', str(cache),
                  '-o', str(tmp_path / 'bad.json'))
        assert bad.returncode == 2 and message in bad.stderr, bad.stderr
        assert 'Traceback' not in bad.stderr and not (tmp_path / 'bad.json').exists()
