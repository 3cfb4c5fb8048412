"""Arm reachability: IK checked by an independent FK, table and out-of-reach cases."""
import numpy as np
import pinocchio as pin
import pytest

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.base.resources import SHIPPED_ARMS
from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.search.planner import PlannerParams, hand_grasp_centre, plan
from grasp_planner_ros.core.selection.arm import ArmModel, ring_bases
from grasp_planner_ros.core.selection.environment import Environment, Obstacle, pose_matrix
from grasp_planner_ros.core.selection.selector import GraspSelector

from ...conftest import SHIPPED_OBJECTS
from ...grasp_checker import link_poses, read_robot

ARM_URDF = SHIPPED_ARMS / 'arm6' / 'arm6.urdf'


@pytest.fixture(scope='module')
def arm():
    return ArmModel('arm6')


def mount_pose(q, base):
    """hand_mount pose (world) by the checker's own numpy FK of the arm URDF."""
    robot = read_robot(ARM_URDF)
    names = [j for j, d in robot.joints.items() if d['type'] == 'revolute']
    return link_poses(robot, dict(zip(names, q)), base)['hand_mount']


def test_ik_reaches_reachable_poses(arm):
    rng = np.random.default_rng(5)
    solved = 0
    for _ in range(15):
        q = rng.uniform(arm.model.lowerPositionLimit * 0.8, arm.model.upperPositionLimit * 0.8)
        pin.framesForwardKinematics(arm.model, arm.data, q)
        target = arm.data.oMf[arm.tip].homogeneous.copy()
        sol = arm.ik(target)
        if sol is None:
            continue
        solved += 1
        assert np.all(sol >= arm.model.lowerPositionLimit - 1e-9)
        assert np.all(sol <= arm.model.upperPositionLimit + 1e-9)
        got = mount_pose(sol, np.eye(4))
        assert np.linalg.norm(got[:3, 3] - target[:3, 3]) < 1.5e-3
        rot = got[:3, :3].T @ target[:3, :3]
        assert np.arccos(np.clip((np.trace(rot) - 1) / 2, -1, 1)) < 0.02
    assert solved >= 11


def test_far_target_is_unreachable(arm):
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]
    assert arm.reach(far, [np.eye(4)], Environment([])) is None


@pytest.fixture(scope='module')
def mug():
    hand = load_hand('sah_right')
    grasps = plan(hand, SHIPPED_OBJECTS / 'mug.obj', 1.0,
                  PlannerParams(positions=30, orientations=40))
    return GraspSelector(hand, grasps, hand_grasp_centre(hand), 0.1)


def test_selection_with_arm_on_a_table(arm, mug):
    obj = pose_matrix([0.5, 0.0, 0.0], [0, 0, 0, 1], 'object')
    table = Environment([Obstacle('plane', (0.0, 0.0, 1.0, 0.0))])
    bases = ring_bases(obj[:3, 3], 0.3, 0.9, 30)
    result = mug.select(obj, table, 3, arm, bases)
    assert result.grasps, result.rejected
    for s in result.grasps:
        got = mount_pose(s.arm.q, s.arm.base)
        assert np.linalg.norm(got[:3, 3] - s.palm_pose[:3, 3]) < 1.5e-3
        assert any(np.allclose(s.arm.base, b) for b in bases)
    again = mug.select(obj, table, 3, arm, bases)
    assert [s.rank for s in again.grasps] == [s.rank for s in result.grasps]


def test_object_out_of_reach_returns_nothing_and_says_why(arm, mug):
    obj = pose_matrix([3.0, 0.0, 0.0], [0, 0, 0, 1], 'object')
    result = mug.select(obj, Environment([]), 3, arm, [np.eye(4)])
    assert result.grasps == []
    assert result.rejected['arm_unreachable'] == result.examined == len(mug.list.grasps)


def test_bad_arm_inputs(tmp_path):
    (tmp_path / 'a.yaml').write_text('urdf: none.urdf\n')
    with pytest.raises(PlannerInputError, match='tip_link'):
        ArmModel(tmp_path / 'a.yaml')
    with pytest.raises(PlannerInputError, match='r_min'):
        ring_bases(np.zeros(3), 1.0, 0.5, 10)
