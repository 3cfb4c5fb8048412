"""The grasp planner node: serves sorted grasp lists over services, an action and topics.

Parameters: ros/node/parameters.py (declared with ranges, checked at start: a bad value
stops the node with its name and exit status 2) and ``config/default.yaml``.
Interfaces (server.py): service ``~/get_grasps`` (grasp_planner_interfaces/GetGrasps),
service ``~/select_grasps`` (SelectGrasps: the valid grasps where the object is, paper
3.7), action ``~/compute_grasps`` (ComputeGrasps), and the latched topics of topics.py.
With ``record_path`` set, everything published and every answer goes into an MCAP file.
``node/lifecycle_node.py`` holds the managed (lifecycle) variant of the same node.

Shutdown: the executor spins in a thread while the main thread waits for SIGINT or
SIGTERM (its own handlers, not rclpy's, so a signal is seen in every state); then
computations stop at their next check, running callbacks get 5 s, the recording is
finished and the node destroyed. A watchdog finishes the recording and exits if that
takes over 10 s; a background thread still busy at the end (a model being built) does
not hold the exit.
"""
from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
from collections.abc import Callable

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .parameters import ConfigError, declare, getter, read_configuration
from .server import GraspServer, executor_threads

SHUTDOWN_SECONDS = 10.0


class GraspPlannerNode(Node):
    """Serves the grasp lists of a catalogue of objects for one hand."""

    def __init__(self) -> None:
        super().__init__('grasp_planner')
        declare(self)
        get = getter(self)
        hand, catalogue, params = read_configuration(get)
        self.server = GraspServer(self, get, hand, catalogue, params)
        self.server.open()
        if get('precompute_at_start'):
            self.server.start_precompute()
        self.get_logger().info(f'{self.get_fully_qualified_name()}: up for hand {hand.name}, '
                               f'objects {", ".join(catalogue)}')


def _hard_exit(server: GraspServer | None) -> None:
    """Finish the recording and leave: the orderly shutdown took too long."""
    try:
        if server is not None:
            server.close()
    finally:
        os._exit(0)


def init(args: list[str] | None) -> threading.Event:
    """Initialise rclpy with the node's own SIGINT / SIGTERM handling (module doc).

    rclpy's handlers are left out: the main thread only waits for a signal while the
    executor spins in another thread, so a signal is seen in every state. SIGUSR1 dumps
    every thread's stack to stderr (for a node that seems stuck).
    """
    rclpy.init(args=args if args is not None else sys.argv,
               signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    return stop


def spin(node: Node, server: Callable[[], GraspServer | None], stop: threading.Event) -> int:
    """Spin ``node`` until ``stop`` is set (a signal), then shut down in order (module doc).

    ``server``: returns the node's current server (None when a lifecycle node has none).
    """
    executor = MultiThreadedExecutor(num_threads=executor_threads(getter(node)))
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, name='executor', daemon=True)
    spinner.start()
    while not stop.wait(0.5) and spinner.is_alive():
        pass
    watchdog = threading.Timer(SHUTDOWN_SECONDS, _hard_exit, args=(server(),))
    watchdog.daemon = True
    watchdog.start()
    current = server()
    if current is not None:
        current.stop()
    executor.shutdown(timeout_sec=5.0)
    spinner.join(5.0)
    if current is not None:
        current.close()
    node.destroy_node()
    rclpy.try_shutdown()
    watchdog.cancel()
    busy = [t for t in threading.enumerate()
            if t is not threading.main_thread() and t.is_alive() and t is not watchdog]
    if busy:
        # A thread still inside C++ code (a model being built) when the interpreter
        # finalises can abort the process ("terminate called without an active
        # exception"): everything is saved, so leave without finalising.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0)
    return 0


def run(make_node: Callable[[], Node], program: str, args: list[str] | None) -> int:
    """Run a node (plain or lifecycle) until a signal; a bad parameter is exit status 2.

    ``make_node`` builds the node after rclpy is set up; it has a ``server`` attribute.
    """
    stop = init(args)
    try:
        node = make_node()
    except ConfigError as exc:
        print(f'{program}: error: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    return spin(node, lambda: node.server, stop)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``grasp_planner_node`` (standard --ros-args are accepted)."""
    return run(GraspPlannerNode, 'grasp_planner_node', args)


if __name__ == '__main__':
    sys.exit(main())
