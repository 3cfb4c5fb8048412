"""MCAP recording of a live node, read back, then replayed and compared field by field."""
from __future__ import annotations

import itertools
import signal
import subprocess

import pytest
import rclpy
from geometry_msgs.msg import PoseArray
from grasp_planner_interfaces.msg import GraspListInfo
from grasp_planner_interfaces.action import ComputeGrasps
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState

from grasp_planner_ros.ros.bags.recording import definition_text
from grasp_planner_ros.ros.node.topics import LATCHED, latched

from ..conftest import (BIN, NodeProcess, call, goal_result, spin_until, start_goal,
                        wait_for_service, write_params)

POSES, JOINTS = '/grasp_planner/grasp_poses', '/grasp_planner/grasp_joint_states'
INFO = '/grasp_planner/grasp_list_info'


def pose_tuple(msg: PoseArray):
    return (msg.header.frame_id, msg.header.stamp.sec, msg.header.stamp.nanosec,
            [(p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y,
              p.orientation.z, p.orientation.w) for p in msg.poses])


def received(got: dict, count: int):
    """A condition: ``count`` lists have arrived (PoseArray and info, their JointStates)."""
    def done() -> bool:
        if len(got['poses']) < count or len(got['info']) < count:
            return False
        stamp = got['info'][-1].header.stamp
        return sum(j.header.stamp == stamp for j in got['joints']) >= got['info'][-1].count
    return done


ANSWERS = {name: f'/grasp_planner/{name}/answers'
           for name in ('get_grasps', 'select_grasps', 'compute_grasps')}


def rosbags_messages(path):
    """(topic, message type, decoded message) of every record, read by rosbags alone.

    No type store is given: rosbags builds its types from the definitions in the file.
    """
    from rosbags.highlevel import AnyReader
    with AnyReader([path]) as reader:
        return [(c.topic, c.msgtype, reader.deserialize(raw, c.msgtype))
                for c, _, raw in reader.messages()]


def test_record_read_back_and_replay(ros, tmp_path, spawned):
    rec = tmp_path / 'session.mcap'
    params = write_params(tmp_path / 'p.yaml', cache_dir=str(tmp_path / 'cache'),
                          record_path=str(rec))
    proc = NodeProcess(params, tmp_path / 'node.log')
    spawned.append(proc)
    client_node = rclpy.create_node('rec_client')
    live = {'poses': [], 'joints': [], 'info': []}
    client_node.create_subscription(PoseArray, POSES, live['poses'].append, LATCHED)
    client_node.create_subscription(JointState, JOINTS, live['joints'].append, latched(100))
    client_node.create_subscription(GraspListInfo, INFO, live['info'].append, LATCHED)
    client = wait_for_service(client_node, GetGrasps, '/grasp_planner/get_grasps')
    proc.wait_ready()
    resp = call(client_node, client, GetGrasps.Request(object_id='box', max_count=6))
    assert resp.success
    spin_until(client_node, received(live, 1), 30, 'first list on every topic')
    action = ActionClient(client_node, ComputeGrasps, '/grasp_planner/compute_grasps')
    assert action.wait_for_server(timeout_sec=20)
    _, result = goal_result(client_node, start_goal(
        client_node, action, ComputeGrasps.Goal(object_id='box', positions=20, orientations=35)))
    assert result.success
    spin_until(client_node, received(live, 2), 30, 'second list on every topic')
    select = wait_for_service(client_node, SelectGrasps, '/grasp_planner/select_grasps')
    sel_req = SelectGrasps.Request(object_id='box', max_count=4)
    sel_req.object_pose.header.frame_id = 'world'
    sel_req.object_pose.pose.orientation.w = 1.0
    selected = call(client_node, select, sel_req)
    assert selected.success and selected.grasps
    spin_until(client_node, received(live, 3), 30, 'select list on every topic')
    assert proc.stop(signal.SIGINT) == 0, (tmp_path / 'node.log').read_text()
    assert len(live['poses']) == 3 and len(live['info']) == 3
    # The live subscriptions stay and also receive the replay below: keep what they got.
    live = {k: list(v) for k, v in live.items()}

    # The file as rosbag2 and Foxglove read it: the indexed mcap reader.
    with open(rec, 'rb') as handle:
        reader = make_reader(handle)
        header = reader.get_header()
        summary = reader.get_summary()
        records = list(reader.iter_messages())
    assert header.profile == 'ros2'
    assert summary is not None and summary.statistics.message_count == len(records)
    schemas = {s.name: s for s in summary.schemas.values()}
    assert schemas['geometry_msgs/msg/PoseArray'].encoding == 'ros2msg'
    text = schemas['geometry_msgs/msg/PoseArray'].data.decode()
    assert text == definition_text('geometry_msgs/msg/PoseArray')
    assert 'MSG: geometry_msgs/msg/Pose\n' in text and 'MSG: std_msgs/msg/Header\n' in text
    assert all('/msg/' in name for name in schemas)  # no srv/ or action/ types
    channels = {c.topic: c for c in summary.channels.values()}
    for topic in (POSES, JOINTS, INFO, '/grasp_planner/grasp_markers'):
        assert channels[topic].message_encoding == 'cdr'
        assert 'durability: transient_local' in channels[topic].metadata['offered_qos_profiles']
    assert set(ANSWERS.values()) <= set(channels)

    # A third-party reader (rosbags), from the definitions in the file alone: every
    # message decodes, and the bytes are exactly the CDR content (rosbags re-encodes
    # each to the same length).
    third = rosbags_messages(rec)
    assert len(third) == len(records)
    from rosbags.highlevel import AnyReader
    with AnyReader([rec]) as any_reader:
        for c, _, raw in any_reader.messages():
            again = any_reader.typestore.serialize_cdr(any_reader.deserialize(raw, c.msgtype),
                                                       c.msgtype)
            assert len(again) == len(raw), (c.topic, len(again), len(raw))
    # And mcap_ros2's own CDR decoder (as Foxglove reads it), not rclpy.
    factory = DecoderFactory()
    for schema, channel, message in records:
        factory.decoder_for('cdr', schema)(message.data)
    by_topic = {}
    for topic, _, msg in third:
        by_topic.setdefault(topic, []).append(msg)
    assert [[p.position.x for p in m.poses] for m in by_topic[POSES]] == \
        [[p.position.x for p in m.poses] for m in live['poses']]
    assert [list(m.position) for m in by_topic[JOINTS]] == \
        [list(m.position) for m in live['joints']]
    assert [(m.object_id, m.request, m.count) for m in by_topic[INFO]] == \
        [(m.object_id, m.request, m.count) for m in live['info']]
    got = by_topic[ANSWERS['get_grasps']][0]
    assert got.interface == 'get_grasps' and got.object_id == 'box' and got.success
    assert [g.id for g in got.grasps] == [g.id for g in resp.grasps]
    computed = by_topic[ANSWERS['compute_grasps']][0]
    assert computed.success and computed.total_count == result.grasp_count
    chosen = by_topic[ANSWERS['select_grasps']][0]
    assert [g.palm_pose.header.frame_id for g in chosen.grasps] == ['world'] * \
        len(selected.grasps)
    assert [g.rank for g in chosen.grasps] == [g.rank for g in selected.grasps]

    # Replay: a fresh latched subscriber gets the last list, identical to the live one.
    printed = subprocess.run([str(BIN / 'grasp-planner'), 'replay', str(rec), '--print'],
                             capture_output=True, text=True, timeout=120)
    assert printed.returncode == 0 and f'printed {len(records)} messages' in printed.stdout
    replay = subprocess.Popen([str(BIN / 'grasp-planner'), 'replay', str(rec), '--rate', '5',
                               '--hold', '30'], stdout=subprocess.PIPE, text=True)
    again = {'poses': [], 'info': []}
    client_node.create_subscription(PoseArray, POSES, again['poses'].append, LATCHED)
    client_node.create_subscription(GraspListInfo, INFO, again['info'].append, LATCHED)
    # Wait for what is asserted: the last list on both topics (the replay republishes
    # every list in turn).
    spin_until(client_node, lambda: again['poses'] and again['info'] and
               pose_tuple(again['poses'][-1]) == pose_tuple(live['poses'][-1]) and
               again['info'][-1].request == 'select_grasps',
               60, 'the last recorded list on the replayed topics')
    replay.terminate()
    replay.wait(30)
    client_node.destroy_node()
    assert pose_tuple(again['poses'][-1]) == pose_tuple(live['poses'][-1])
    assert again['info'][-1].header.stamp == live['info'][-1].header.stamp


def test_killed_node_recording_recovers_and_restart_keeps_it(ros, tmp_path, spawned):
    """SIGKILL leaves no footer: `grasp-planner recover` makes it whole; a restart keeps it."""
    from rosbags.highlevel import AnyReader
    rec = tmp_path / 'crash.mcap'
    params = write_params(tmp_path / 'p.yaml', cache_dir=str(tmp_path / 'cache'),
                          record_path=str(rec), object_ids="['box']")
    proc = NodeProcess(params, tmp_path / 'node.log')
    spawned.append(proc)
    client_node = rclpy.create_node('crash_client')
    client = wait_for_service(client_node, GetGrasps, '/grasp_planner/get_grasps')
    for count in (3, 5, 7):
        req = GetGrasps.Request(object_id='box', max_count=count, packed=count == 5)
        assert call(client_node, client, req).success
    proc.proc.kill()
    proc.proc.wait()
    with pytest.raises(Exception):  # rosbags needs the summary a killed writer never wrote
        with AnyReader([rec]):
            pass
    r = subprocess.run([str(BIN / 'grasp-planner'), 'recover', str(rec)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    recovered = rosbags_messages(rec)
    answers = [m for t, _, m in recovered if t == ANSWERS['get_grasps'] and m.success]
    counts = [len(a.grasps) or len(a.packed_grasps.ranks) for a in answers]
    # Every answer the node sent is recorded: a request the client resent (no answer in
    # 10 s on a loaded machine, seen once in CI) is answered, and recorded, twice.
    assert [k for k, _ in itertools.groupby(counts)] == [3, 5, 7], counts
    assert f'recovered {len(recovered)} messages' in r.stdout
    size = rec.stat().st_size
    again = NodeProcess(params, tmp_path / 'node2.log')
    spawned.append(again)
    assert call(client_node, client, GetGrasps.Request(object_id='box', max_count=2)).success
    assert again.stop() == 0, (tmp_path / 'node2.log').read_text()
    client_node.destroy_node()
    assert rec.stat().st_size == size  # the earlier recording is kept whole
    second = tmp_path / 'crash_1.mcap'
    ids = [m.object_id for t, _, m in rosbags_messages(second)
           if t == ANSWERS['get_grasps'] and m.success]
    assert ids and set(ids) == {'box'}, ids  # twice if the call was resent
    assert 'recording to' in (tmp_path / 'node2.log').read_text()


def test_corrupt_recording_is_refused(tmp_path):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(b'not an mcap file at all')
    r = subprocess.run([str(BIN / 'grasp-planner'), 'replay', str(bad), '--print'],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and 'not a readable MCAP recording' in r.stderr
    assert 'Traceback' not in r.stderr


def test_unfinished_and_truncated_files_read_up_to_the_damage(tmp_path):
    from geometry_msgs.msg import Pose

    from grasp_planner_ros.ros.bags.recording import McapRecorder, read_messages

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
    # Every cut through the summary and footer (where the index is looked for first)
    # as well as one through the messages: read up to the damage, never an error.
    for cut in [len(data) // 2] + list(range(len(data) - 300, len(data))):
        short = tmp_path / f'cut{cut}.mcap'
        short.write_bytes(data[:cut])
        part = [m.header.frame_id for _, _, m, _, _ in read_messages(short)]
        assert 0 < len(part) <= len(got) and part == sent[:len(part)]
    recorder.close()
    assert [m.header.frame_id for _, _, m, _, _ in read_messages(path)] == sent
    closed = path.read_bytes()  # and every cut through a real summary and footer
    for cut in range(len(closed) - 300, len(closed)):
        short = tmp_path / f'closed{cut}.mcap'
        short.write_bytes(closed[:cut])
        part = [m.header.frame_id for _, _, m, _, _ in read_messages(short)]
        assert part == sent[:len(part)] and len(part) >= len(got)
