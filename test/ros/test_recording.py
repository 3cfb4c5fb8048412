"""MCAP recording of a live node, read back, then replayed and compared field by field."""
from __future__ import annotations

import signal
import subprocess

import rclpy
from geometry_msgs.msg import PoseArray
from grasp_planner_interfaces.action import ComputeGrasps
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.action import ActionClient
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from grasp_planner_ros.ros.node import LATCHED
from grasp_planner_ros.ros.recording import definition_text

from .conftest import (BIN, NodeProcess, call, goal_result, spin_until, start_goal,
                       wait_for_service, write_params)

POSES, JOINTS = '/grasp_planner/grasp_poses', '/grasp_planner/grasp_joint_states'


def pose_tuple(msg: PoseArray):
    return (msg.header.frame_id, msg.header.stamp.sec, msg.header.stamp.nanosec,
            [(p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y,
              p.orientation.z, p.orientation.w) for p in msg.poses])


def joint_tuple(msg: JointState):
    return (msg.header.frame_id, msg.header.stamp.sec, list(msg.name), list(msg.position))


def received(got: dict, count: int):
    """A condition: ``count`` PoseArray and ``count`` JointState messages have arrived."""
    return lambda: len(got['poses']) >= count and len(got['joints']) >= count


def test_record_read_back_and_replay(ros, tmp_path, spawned):
    rec = tmp_path / 'session.mcap'
    params = write_params(tmp_path / 'p.yaml', cache_dir=str(tmp_path / 'cache'),
                          record_path=str(rec))
    proc = NodeProcess(params, tmp_path / 'node.log')
    spawned.append(proc)
    client_node = rclpy.create_node('rec_client')
    live = {'poses': [], 'joints': []}
    client_node.create_subscription(PoseArray, POSES, live['poses'].append, LATCHED)
    client_node.create_subscription(JointState, JOINTS, live['joints'].append, LATCHED)
    client = wait_for_service(client_node, GetGrasps, '/grasp_planner/get_grasps')
    resp = call(client_node, client, GetGrasps.Request(object_id='box', max_count=6))
    assert resp.success
    spin_until(client_node, received(live, 1), 30, 'first list on both topics')
    action = ActionClient(client_node, ComputeGrasps, '/grasp_planner/compute_grasps')
    assert action.wait_for_server(timeout_sec=20)
    _, result = goal_result(client_node, start_goal(
        client_node, action, ComputeGrasps.Goal(object_id='box', positions=20, orientations=35)))
    assert result.success
    spin_until(client_node, received(live, 2), 30, 'second list on both topics')
    select = wait_for_service(client_node, SelectGrasps, '/grasp_planner/select_grasps')
    sel_req = SelectGrasps.Request(object_id='box', max_count=4)
    sel_req.object_pose.header.frame_id = 'world'
    sel_req.object_pose.pose.orientation.w = 1.0
    selected = call(client_node, select, sel_req)
    assert selected.success and selected.grasps
    spin_until(client_node, received(live, 3), 30, 'select list on both topics')
    assert proc.stop(signal.SIGINT) == 0, (tmp_path / 'node.log').read_text()
    assert len(live['poses']) == 3 and len(live['joints']) == 3

    # The file as rosbag2 and Foxglove read it.
    with open(rec, 'rb') as handle:
        reader = make_reader(handle)
        header = reader.get_header()
        summary = reader.get_summary()
        records = list(reader.iter_messages())
    assert header.profile == 'ros2'
    assert summary is not None and summary.statistics.message_count == len(records)
    schemas = {s.name: s for s in summary.schemas.values()}
    assert schemas['geometry_msgs/PoseArray'].encoding == 'ros2msg'
    text = schemas['geometry_msgs/PoseArray'].data.decode()
    assert text == definition_text('geometry_msgs/msg/PoseArray')
    assert 'MSG: geometry_msgs/Pose\n' in text and 'MSG: std_msgs/Header\n' in text
    channels = {c.topic: c for c in summary.channels.values()}
    for topic in (POSES, JOINTS, '/grasp_planner/grasp_markers'):
        assert channels[topic].message_encoding == 'cdr'
        assert 'durability: transient_local' in channels[topic].metadata['offered_qos_profiles']
    assert '/grasp_planner/get_grasps/responses' in channels
    assert '/grasp_planner/compute_grasps/results' in channels
    # Every record decodes from the schema text in the file alone (as Foxglove reads it,
    # with mcap_ros2's own CDR decoder, not rclpy), and agrees with rclpy's decoding.
    factory = DecoderFactory()
    for schema, channel, message in records:
        decoded = factory.decoder_for('cdr', schema)(message.data)
        if channel.topic == POSES:
            assert [p.position.x for p in decoded.poses] == \
                [p.position.x for p in deserialize_message(message.data, PoseArray).poses]
        elif channel.topic == '/grasp_planner/get_grasps/responses':
            assert [g.id for g in decoded.grasps] == [g.id for g in deserialize_message(
                message.data, GetGrasps.Response).grasps]
    recorded_sel = [deserialize_message(m.data, SelectGrasps.Response) for _, c, m in records
                    if c.topic == '/grasp_planner/select_grasps/responses']
    assert [g.palm_pose.header.frame_id for g in recorded_sel[0].grasps] == ['world'] * \
        len(selected.grasps)
    assert [g.rank for g in recorded_sel[0].grasps] == [g.rank for g in selected.grasps]
    recorded = [deserialize_message(m.data, PoseArray) for _, c, m in records
                if c.topic == POSES]
    assert [pose_tuple(m) for m in recorded] == [pose_tuple(m) for m in live['poses']]
    responses = [deserialize_message(m.data, GetGrasps.Response) for _, c, m in records
                 if c.topic == '/grasp_planner/get_grasps/responses']
    assert [g.id for g in responses[0].grasps] == [g.id for g in resp.grasps]

    # Replay: a fresh latched subscriber gets the last list, identical to the live one.
    printed = subprocess.run([str(BIN / 'grasp-planner'), 'replay', str(rec), '--print'],
                             capture_output=True, text=True, timeout=120)
    assert printed.returncode == 0 and f'printed {len(records)} messages' in printed.stdout
    replay = subprocess.Popen([str(BIN / 'grasp-planner'), 'replay', str(rec), '--rate', '5',
                               '--hold', '30'], stdout=subprocess.PIPE, text=True)
    again = {'poses': [], 'joints': []}
    client_node.create_subscription(PoseArray, POSES, again['poses'].append, LATCHED)
    client_node.create_subscription(JointState, JOINTS, again['joints'].append, LATCHED)
    # Wait for what is asserted: the last list on *both* topics (the replay republishes
    # every list in turn, so the PoseArray can match before the last JointState arrives).
    spin_until(client_node, lambda: again['poses'] and again['joints'] and
               pose_tuple(again['poses'][-1]) == pose_tuple(live['poses'][-1]) and
               joint_tuple(again['joints'][-1]) == joint_tuple(live['joints'][-1]),
               60, 'the last recorded list on both replayed topics')
    replay.terminate()
    replay.wait(30)
    client_node.destroy_node()
    assert pose_tuple(again['poses'][-1]) == pose_tuple(live['poses'][-1])
    assert joint_tuple(again['joints'][-1]) == joint_tuple(live['joints'][-1])


def test_corrupt_recording_is_refused(tmp_path):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(b'not an mcap file at all')
    r = subprocess.run([str(BIN / 'grasp-planner'), 'replay', str(bad), '--print'],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and 'not a readable MCAP recording' in r.stderr
    assert 'Traceback' not in r.stderr


def test_unfinished_and_truncated_files_read_up_to_the_damage(tmp_path):
    from geometry_msgs.msg import Pose

    from grasp_planner_ros.ros.recording import McapRecorder, read_messages

    path = tmp_path / 'open.mcap'
    recorder = McapRecorder(path)  # never closed: as after SIGKILL
    sent = []
    for i in range(40):
        msg = PoseArray(poses=[Pose() for _ in range(5 + i)])
        msg.header.frame_id = f'm{i}'
        recorder.write('/poses', msg, LATCHED)
        sent.append(msg.header.frame_id)
    got = [m.header.frame_id for _, _, m, _, _ in read_messages(path)]
    assert 30 < len(got) <= 40 and got == sent[:len(got)]
    data = path.read_bytes()
    for cut in (len(data) // 2, len(data) - 7):
        short = tmp_path / f'cut{cut}.mcap'
        short.write_bytes(data[:cut])
        part = [m.header.frame_id for _, _, m, _, _ in read_messages(short)]
        assert 0 < len(part) <= len(got) and part == sent[:len(part)]
    recorder.close()
    assert [m.header.frame_id for _, _, m, _, _ in read_messages(path)] == sent
