"""The thin ROS 2 layer over the core: the node, its messages, recordings, clients.

Subpackages, bottom up: ``messages`` (core <-> ROS messages; may import the core),
``bags`` (MCAP recording as rosbag2 writes it, replay; imports nothing of the package),
``clients`` (service clients: steady latency, the demo, the soak; nothing of the
package), ``node`` (the node itself; may import the core, jobs, batch, messages, bags).
"""
