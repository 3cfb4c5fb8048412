#!/usr/bin/env python3
"""What a depth camera's cloud adds to ``~/select_grasps``: the node, a 640 x 480 cloud.

The node (its console script, SAH, the mug) and this client as two processes. The
scene: the mug on a table with three boxes around it, 1 to 3 cm away; the cloud: the
simulated depth camera (core/picking/camera.py, Kinect noise) 0.7 m away looking down
50 degrees, organised 640 x 480 (307 200 points, about 8 % missing), x y z float32 and
x y z float32 as a driver publishes it. ``select_grasps`` for 5 grasps with the table
plane, ``--calls`` times each, interleaved: without obstacles, with the three neighbours
as boxes (what the stack would send knowing them exactly), with the camera's cloud, and
two requests the node refuses at their first check (max_count 0), with and without the
cloud (what carrying the message costs); the median and p90 of each and the differences
of the medians. In-process, the
same selection's cloud preparation (crop, thinning, KD-tree) is timed alone.
"""
from __future__ import annotations

import argparse
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(151, 200)))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
import trimesh  # noqa: E402
from geometry_msgs.msg import Pose  # noqa: E402
from grasp_planner_interfaces.srv import SelectGrasps  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from shape_msgs.msg import SolidPrimitive  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from grasp_planner_ros.core.base.resources import resolve_object  # noqa: E402
from grasp_planner_ros.core.picking.camera import DepthCamera, look_at  # noqa: E402
from grasp_planner_ros.ros.clients.client import call_service  # noqa: E402
from grasp_planner_ros.ros.messages.clouds import xyz_cloud  # noqa: E402
from machine import machine_line  # noqa: E402 (benchmarks/ is on sys.path)

BIN = Path(sys.executable).parent
PARAMS = """grasp_planner:
  ros__parameters:
    hand_description: sah_right
    object_ids: [mug]
    objects:
      mug: {{mesh: mug.obj, frame_id: mug}}
    positions: {frames}
    orientations: {frames}
    cache_dir: {cache}
    max_select_seconds: 5.0
"""
# Requests the node refuses at their first check (max_count 0), with and without the
# cloud: the difference is what carrying the message costs (DDS, rclpy's conversions).
REFUSED = 'refused at once, with the cloud'
REFUSED_BARE = 'refused at once, no cloud'
NEIGHBOURS = [((0.05, 0.04, 0.10), (0.5, 0.085, 0.05)), ((0.06, 0.06, 0.06), (0.5, -0.09, 0.03)),
              ((0.04, 0.08, 0.12), (0.395, 0.0, 0.06))]


def scene_cloud(mug: trimesh.Trimesh, lift: float) -> np.ndarray:
    """The camera's organised cloud (480, 640, 3) of the mug and its neighbours on a table."""
    hull = mug.convex_hull  # a ray cast needs the visible surface, not the parts
    body = (f'<geom type="mesh" mesh="mug" pos="0.5 0 {lift}"/>'
            + ''.join(f'<geom type="box" size="{s[0] / 2} {s[1] / 2} {s[2] / 2}" '
                      f'pos="{p[0]} {p[1]} {p[2]}"/>' for s, p in NEIGHBOURS))
    xml = (f'<mujoco><asset><mesh name="mug" vertex="{" ".join(map(str, hull.vertices.ravel()))}"'
           f' face="{" ".join(map(str, hull.faces.ravel()))}"/></asset><worldbody>'
           f'<geom type="box" size="0.6 0.6 0.02" pos="0.5 0 -0.02"/>{body}</worldbody></mujoco>')
    model = mujoco.MjModel.from_xml_string(xml)
    tilt = np.deg2rad(50.0)
    eye = np.array([0.5 - 0.7 * np.cos(tilt), 0.0, 0.7 * np.sin(tilt)])
    return DepthCamera(look_at(eye, (0.5, 0.0, 0.04))).capture(model, mujoco.MjData(model), 1)


def request(lift: float, cloud=None, boxes: bool = False, count: int = 5
            ) -> SelectGrasps.Request:
    """The mug's selection: bare, with the cloud, or with the neighbours as boxes."""
    req = SelectGrasps.Request(object_id='mug', max_count=count, use_support_plane=True)
    for size, position in NEIGHBOURS if boxes else ():
        req.primitives.append(SolidPrimitive(type=SolidPrimitive.BOX, dimensions=list(size)))
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = position
        pose.orientation.w = 1.0
        req.primitive_poses.append(pose)
    req.object_pose.header.frame_id = 'world'
    req.object_pose.pose.position.x = 0.5
    req.object_pose.pose.position.z = lift
    req.object_pose.pose.orientation.w = 1.0
    req.support_plane.coef = [0.0, 0.0, 1.0, 0.0]
    if cloud is not None:
        req.scene_cloud = cloud
    return req


def main() -> None:
    """Start the node, time the selections, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--calls', type=int, default=40)
    parser.add_argument('--frames', type=int, default=60,
                        help="the mug list's positions and orientations (each)")
    args = parser.parse_args()
    print(machine_line() + '\n', flush=True)
    mug = trimesh.load(resolve_object('mug.obj'), force='mesh')
    lift = -float(mug.bounds[0, 2])
    organised = scene_cloud(mug, lift)
    points = organised.reshape(-1, 3)
    cloud = xyz_cloud(points, Header(frame_id='world'))
    cloud.height, cloud.width, cloud.row_step = 480, 640, 640 * 12
    missing = float(np.mean(~np.isfinite(points).all(axis=1)))
    folder = Path(tempfile.mkdtemp(prefix='bench_cloud_'))
    params = folder / 'params.yaml'
    params.write_text(PARAMS.format(cache=Path.home() / '.cache' / 'grasp_planner_ros',
                                    frames=args.frames))
    proc = subprocess.Popen([str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file',
                             str(params)], stdout=open(folder / 'node.log', 'w'),
                            stderr=subprocess.STDOUT)
    rclpy.init()
    node = rclpy.create_node('bench_cloud')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    client = node.create_client(SelectGrasps, '/grasp_planner/select_grasps')
    try:
        assert client.wait_for_service(timeout_sec=600)
        while True:  # until the list is computed and the job processes are warm
            resp, _ = call_service(executor, client, request(lift), 600)
            if resp is not None and resp.success:
                break
            time.sleep(1.0)
        times: dict[str, list[float]] = {'no obstacles': [], 'neighbours as boxes': [],
                                         'camera cloud': [], REFUSED: [], REFUSED_BARE: []}
        answers = {}
        for i in range(args.calls + 2):
            for name, req in (('no obstacles', request(lift)),
                              ('neighbours as boxes', request(lift, boxes=True)),
                              ('camera cloud', request(lift, cloud)),
                              (REFUSED, request(lift, cloud, count=0)),
                              (REFUSED_BARE, request(lift, count=0))):
                t0 = time.perf_counter()
                resp, _ = call_service(executor, client, req, 60)
                dt = (time.perf_counter() - t0) * 1000
                assert resp is not None and resp.success != name.startswith('refused'), resp
                answers[name] = resp
                if i >= 2:  # two warm-up rounds
                    times[name].append(dt)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        proc.send_signal(signal.SIGINT)
        proc.wait(60)
    print(f'Cloud: {len(points)} points ({missing:.1%} missing), '
          f'{len(cloud.data) / 1e6:.1f} MB; {args.calls} calls each, interleaved.\n')
    print('| select_grasps (5 grasps, mug on a table, 3 neighbours) | median (ms) | p90 (ms) '
          '| grasps | rejected |\n|---|---|---|---|---|')
    for name, values in times.items():
        values.sort()
        resp = answers[name]
        print(f'| {name} | {statistics.median(values):.1f} | '
              f'{values[int(0.9 * (len(values) - 1))]:.1f} | {len(resp.grasps)} | '
              f'{resp.message.split("rejected: ")[-1] if resp.success else "(refused)"} |')
    median = {name: statistics.median(values) for name, values in times.items()}
    bare = median['camera cloud'] - median['no obstacles']
    boxed = median['camera cloud'] - median['neighbours as boxes']
    carried = median[REFUSED] - median[REFUSED_BARE]
    print(f'\nThe cloud adds {bare:.1f} ms to the median of the bare selection, {boxed:.1f} '
          f'ms to that of the same neighbours given as boxes; carrying it alone {carried:.1f} ms '
          '(the refused requests with and without it).')
    in_process(mug, lift, points, args.frames)


def in_process(mug: trimesh.Trimesh, lift: float, points: np.ndarray, frames: int) -> None:
    """The cloud's preparation alone (crop, plane, thinning, object margin, KD-tree)."""
    from grasp_planner_ros.core.hand.model import load_hand
    from grasp_planner_ros.core.search.planner import PlannerParams, hand_grasp_centre, plan
    from grasp_planner_ros.core.selection.environment import Environment, Obstacle
    from grasp_planner_ros.core.selection.selector import GraspSelector
    hand = load_hand('sah_right')
    grasps = plan(hand, resolve_object('mug.obj'), 1.0,
                  PlannerParams(positions=frames, orientations=frames))
    selector = GraspSelector(hand, grasps, hand_grasp_centre(hand), 0.1, object_mesh=mug)
    pose = np.eye(4)
    pose[:3, 3] = (0.5, 0.0, lift)
    env = Environment([Obstacle('plane', (0.0, 0.0, 1.0, 0.0))])
    raw = points.astype(np.float32)
    selector.scene_cloud(raw, 0.005, pose, env, 0.01)  # the surface samples, once per list
    spans = []
    for _ in range(20):
        t0 = time.perf_counter()
        cloud = selector.scene_cloud(raw, 0.005, pose, env, 0.01)
        spans.append((time.perf_counter() - t0) * 1000)
    print(f'In-process preparation of the cloud: median {statistics.median(spans):.1f} ms, '
          f'{len(cloud.points)} obstacle points kept.')


if __name__ == '__main__':
    main()
