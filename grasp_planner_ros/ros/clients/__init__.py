"""Clients of the node's services: steady-latency calls, the demo client, the soak client.

``client`` (a long-lived client that waits the way rclpy needs), ``demo``
(``grasp_planner_demo``), ``soak`` (``grasp_planner_soak``). Imports nothing else of the
package: they talk to the node over ROS only.
"""
