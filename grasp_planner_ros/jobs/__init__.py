"""Heavy jobs in worker processes that a host (the node) owns, so that it keeps answering.

``pool.JobPool`` (the host side) starts ``size`` processes of ``worker.py`` at once,
hands each job (``tasks.py``: a computation, a selection, warming a selection's models)
to an idle one and waits for its answer, relaying progress and cancel across the
process boundary; a process that dies is replaced and its job answered with an error.
ROS-free: imports ``core`` only, never rclpy, and nothing imports it but the ROS layer.
"""
