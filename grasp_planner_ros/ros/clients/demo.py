"""``grasp_planner_demo``: call the node's service and print the sorted grasp list.

A manipulation stack does the same: call ``/grasp_planner/get_grasps`` for an object
id, then parse the list best to worst. While the node's cold start is still computing
the list, the answer says so ("computing, N % done"): the demo prints it and asks again.
"""
from __future__ import annotations

import argparse
import sys
import time

import rclpy
from grasp_planner_interfaces.srv import GetGrasps


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``grasp_planner_demo [--object ID] [--count N] [--timeout S]``."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--object', default='mug', help='object id (default mug)')
    ap.add_argument('--count', type=int, default=10, help='grasps to ask for')
    ap.add_argument('--service', default='/grasp_planner/get_grasps')
    ap.add_argument('--timeout', type=float, default=120.0, help='seconds to wait')
    args = ap.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node('grasp_planner_demo')
    try:
        client = node.create_client(GetGrasps, args.service)
        if not client.wait_for_service(timeout_sec=args.timeout):
            print(f'grasp_planner_demo: error: no service {args.service}', file=sys.stderr)
            return 1
        deadline = time.monotonic() + args.timeout
        while True:  # while the node's cold start computes the list, show its progress
            future = client.call_async(GetGrasps.Request(object_id=args.object,
                                                         max_count=args.count))
            rclpy.spin_until_future_complete(node, future,
                                             timeout_sec=max(deadline - time.monotonic(), 0.1))
            resp = future.result()
            if resp is None or resp.success or 'is computing' not in resp.message or \
                    time.monotonic() > deadline:
                break
            print(f'waiting: {resp.message.split(";")[0]}', flush=True)
            time.sleep(1.0)
        if resp is None or not resp.success:
            reason = resp.message if resp is not None else 'no answer in time'
            print(f'grasp_planner_demo: error: {reason}', file=sys.stderr)
            return 1
        print(resp.message)
        print(f"{'rank':>4} {'quality':>7}  {'contacts':<28} palm position in "
              f"{resp.grasps[0].palm_pose.header.frame_id if resp.grasps else '-'} (m)")
        for g in resp.grasps:
            p = g.palm_pose.pose.position
            fingers = ','.join(c.finger for c in g.contacts)
            print(f'{g.rank:>4} {g.quality:>7.3f}  {fingers:<28} '
                  f'{p.x:+.3f} {p.y:+.3f} {p.z:+.3f}')
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
