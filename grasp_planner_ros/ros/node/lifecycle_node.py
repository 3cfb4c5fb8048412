"""The managed (lifecycle) variant of the grasp planner node: ``grasp_planner_lifecycle_node``.

Transitions (lifecycle_msgs, ``~/change_state``): configure reads and checks the
parameters and loads the hand and every mesh (a bad value fails the transition with
its name in the log), then loads or computes the lists in the background when
``precompute_at_start``; activate creates the services, the action and the latched
topics; deactivate removes them; cleanup and shutdown stop computations and finish the
recording. Parameters, interfaces and answers are those of the plain node (node/plain_node.py).
"""
from __future__ import annotations

import sys

from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn

from .parameters import ConfigError, declare, getter, read_configuration
from .plain_node import run
from .server import GraspServer


class GraspPlannerLifecycleNode(LifecycleNode):
    """The grasp planner as a managed node."""

    def __init__(self) -> None:
        super().__init__('grasp_planner')
        declare(self)
        self.server: GraspServer | None = None

    def on_configure(self, state: State) -> TransitionCallbackReturn:
        """Check the parameters and load hand and meshes; precompute in the background."""
        get = getter(self)
        try:
            hand, catalogue, params = read_configuration(get)
        except ConfigError as exc:
            self.get_logger().error(f'configure failed: {exc}')
            return TransitionCallbackReturn.FAILURE
        self.server = GraspServer(self, get, hand, catalogue, params)
        if get('precompute_at_start'):
            self.server.start_precompute()
        self.get_logger().info(f'configured: hand {hand.name}, objects '
                               f'{", ".join(catalogue)}')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        """Create the services, action and topics."""
        self.server.open()
        self.get_logger().info('active: serving')
        return super().on_activate(state)

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        """Remove the services, action and topics (lists stay in memory)."""
        self.server.close_interfaces()
        return super().on_deactivate(state)

    def _release(self) -> None:
        if self.server is not None:
            self.server.close_interfaces()
            self.server.stop()
            self.server.close()
            self.server = None

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        """Stop computations, finish the recording, drop the configuration."""
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        """As cleanup, from any state."""
        self._release()
        return TransitionCallbackReturn.SUCCESS


def main(args: list[str] | None = None) -> int:
    """Entry point of ``grasp_planner_lifecycle_node`` (unconfigured at start)."""
    return run(GraspPlannerLifecycleNode, 'grasp_planner_lifecycle_node', args)


if __name__ == '__main__':
    sys.exit(main())
