"""Pick trials: seeded placements that settle, then picks that must hold; the report."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.objects.supports import stable_supports
from grasp_planner_ros.core.physics.convex import convex_parts
from grasp_planner_ros.core.picking.scene import build_scene
from grasp_planner_ros.core.picking.trials import run_trials
from grasp_planner_ros.core.search.planner import PlannerParams, hand_grasp_centre, plan
from grasp_planner_ros.core.selection.environment import Environment, Obstacle
from grasp_planner_ros.core.selection.selector import GraspSelector

from ...conftest import SHARED_OBJECTS, SHIPPED_OBJECTS
from .conftest import TABLE


def _on_table_upright(pose: np.ndarray, vertices: np.ndarray) -> bool:
    lowest = (vertices @ pose[:3, :3].T + pose[:3, 3])[:, 2].min()
    return abs(lowest) < 0.003 and pose[:3, 2] @ (0, 0, 1) > 0.999


def test_sah_picks_the_upright_mug_at_the_first_try(sah_mug):
    """Two placements, each a different yaw: both picked by the first selected grasp."""
    report = run_trials(sah_mug.scene, sah_mug.selector, sah_mug.env, np.eye(4),
                        sah_mug.mesh.vertices, 2, seed=3)
    yaws = [t.yaw for t in report.trials]
    assert abs(yaws[0] - yaws[1]) > 1e-3
    for trial in report.trials:
        assert _on_table_upright(trial.rest_pose, sah_mug.mesh.vertices)
        # the placement's yaw is the rest pose's (the mug does not spin as it settles)
        yaw = Rotation.from_matrix(trial.rest_pose[:3, :3]).as_euler('zyx')[0]
        assert abs(np.angle(np.exp(1j * (yaw - trial.yaw)))) < 0.02
        assert trial.first_try and trial.ranks and trial.outcomes[0].rise > 0.08
    assert report.summary()['first_try'] == 2


def test_the_same_seed_places_the_same_way(sah_mug):
    one, two, other = (run_trials(sah_mug.scene, sah_mug.selector, sah_mug.env, np.eye(4),
                                  sah_mug.mesh.vertices, 1, seed=s, tries=1).trials[0]
                       for s in (5, 5, 6))
    assert one.yaw == two.yaw != other.yaw
    assert np.allclose(one.rest_pose, two.rest_pose)
    assert one.outcomes[0] == two.outcomes[0]


def test_a_mug_inside_a_box_has_no_grasp(sah_mug):
    """Nothing selectable: the trial says 'no grasp' and counts as a failure."""
    cage = np.eye(4)
    cage[:3, 3] = (0.0, 0.0, 0.25)
    env = Environment([TABLE, Obstacle('box', (0.6, 0.6, 0.3), cage)])
    scene = build_scene(sah_mug.hand, sah_mug.parts, env, cache_dir=sah_mug.cache)
    report = run_trials(scene, sah_mug.selector, env, np.eye(4), sah_mug.mesh.vertices, 1,
                        seed=0)
    trial = report.trials[0]
    assert not trial.outcomes and trial.first_failure == 'no grasp'
    assert sum(trial.rejected.values()) == len(sah_mug.grasps.grasps)
    assert report.summary() == {'trials': 1, 'first_try': 0, 'within_tries': 0, 'tries': 3,
                                'first_try_slipped_while_lifted': 0,
                                'first_try_rate': 0.0, 'within_tries_rate': 0.0,
                                'first_failures': {'no grasp': 1}}


@pytest.mark.parametrize('kind', ['upright', 'lying'])
def test_allegro_picks_the_box(tmp_path_factory, kind):
    """The Allegro picks the box standing or lying, each of two placements at the first try."""
    cache = tmp_path_factory.mktemp('allegro_box')
    hand = load_hand('allegro_right')
    path = SHIPPED_OBJECTS / 'box.stl'
    grasps = plan(hand, path, 1.0, PlannerParams(positions=30, orientations=40),
                  cache_dir=cache)
    mesh = load_mesh(path)
    env = Environment([TABLE])
    scene = build_scene(hand, convex_parts(mesh, cache), env, cache_dir=cache)
    selector = GraspSelector(hand, grasps, hand_grasp_centre(hand, cache), object_mesh=mesh)
    pose = np.eye(4)
    if kind == 'lying':
        pose[:3, :3] = Rotation.from_euler('x', 90, degrees=True).as_matrix()
    report = run_trials(scene, selector, env, pose, mesh.vertices, 2, seed=1)
    assert [t.first_try for t in report.trials] == [True, True], \
        [t.to_dict() for t in report.trials]
    for trial in report.trials:
        up = trial.rest_pose[:3, :3].T @ (0, 0, 1)  # the box's axis that points up
        assert abs(up[2 if kind == 'upright' else 1]) > 0.99


def test_the_teapot_lying_is_picked_with_grasps_planned_for_its_supports(shared_cache):
    """SAH, the teapot resting on either side (30 x 30 frames): the free list holds no
    grasp clear of the table as listed (one with a finger that touches nothing moved out
    of the table's way at most: core/selection/free_fingers.py); planned for its four most
    probable resting poses, the first selected grasp lifts it in both (a flat object
    lying). The teapot's body in
    MuJoCo: its convex hull (its CoACD parts take over a minute). Its most probable pose,
    upright, is the dome that the SAH's grasps from above do not lift (docs/physics.md).
    """
    hand = load_hand('sah_right')
    path = SHARED_OBJECTS / 'teapot.off'
    mesh = load_mesh(path, 0.001)
    env = Environment([TABLE])
    scene = build_scene(hand, [mesh.convex_hull], env, cache_dir=shared_cache)
    centre = hand_grasp_centre(hand, shared_cache)
    rests = []  # its second and third resting poses (its sides), up turned to world z
    for s in stable_supports(mesh, 3)[1:]:
        pose = np.eye(4)
        pose[:3, :3] = Rotation.align_vectors([(0.0, 0.0, 1.0)], [s.up])[0].as_matrix()
        rests.append(pose)
    outcomes, selectors = {}, {}
    for supports in (0, 4):
        grasps = plan('sah_right', path, 0.001, PlannerParams(positions=30, orientations=30,
                                                              supports=supports),
                      cache_dir=shared_cache)
        selector = selectors[supports] = GraspSelector(hand, grasps, centre, object_mesh=mesh)
        for k, pose in enumerate(rests):
            trial = run_trials(scene, selector, env, pose, mesh.vertices, 1, seed=0,
                               tries=1).trials[0]
            outcomes[supports, k] = trial
            assert trial.settled
    for k in range(len(rests)):
        rest = outcomes[0, k].rest_pose
        assert selectors[0].select(rest, env).grasps == []  # no count asked: none moved
        assert all(s.moved_fingers for s in selectors[0].select(rest, env, 3).grasps)
        picked = outcomes[4, k]
        assert picked.first_try, picked.to_dict()
        assert picked.outcomes[0].rise > 0.08 and picked.outcomes[0].slip < 0.02
