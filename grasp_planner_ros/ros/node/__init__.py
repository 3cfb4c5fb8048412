"""The grasp planner node: parameters, the lists it serves, its services, action and topics.

``parameters`` (declared with descriptors, checked), ``catalogue`` (the lists by object,
computed in the job processes), ``topics`` (latched topics, recording), ``state`` (what
the handlers read of the server), ``services`` and ``action`` (the handlers, functions of
that state), ``server`` (GraspServer: owns the state, registers the handlers),
``plain_node`` and ``lifecycle_node`` (the two executables). May import the core, jobs,
batch, ``messages`` and ``bags``.
"""
