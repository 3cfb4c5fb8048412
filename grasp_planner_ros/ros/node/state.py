"""What the request handlers read of the server: the state the server owns.

The services (services.py) and the action (action.py) are functions of this state;
the server (server.py) implements it and registers them, so nothing here or in them
imports the server back.
"""
from __future__ import annotations

import threading
from contextlib import AbstractContextManager
from typing import Any, Protocol

from rclpy.node import Node

from ...core.lists.grasp_list import GraspList
from ...core.search.planner import PlannerParams
from ...jobs.pool import JobPool
from ..messages.conversions import RequestLimits
from .catalogue import ListStore
from .topics import GraspTopics


class ServerState(Protocol):
    """The node's configuration, lists, job processes and topics (GraspServer)."""

    node: Node
    limits: dict[str, Any]  # the max_* and cloud parameters by name
    params: PlannerParams  # the node's planner parameters (an object may override them)
    store: ListStore
    topics: GraspTopics | None  # None once the node is closing
    jobs: JobPool
    stopping: threading.Event  # set when the node shuts down

    def now(self) -> Any:
        """Return the node clock's time as a builtin_interfaces/Time stamp."""

    def request_limits(self) -> RequestLimits:
        """Geometry limits of a select request (parameters)."""

    def list_for(self, object_id: str) -> tuple[GraspList, bool]:
        """Return an object's list for a service request and whether it came from a cache."""

    def arm_slot(self, use_arm: bool) -> AbstractContextManager[None]:
        """Hold one of the max_arm_selections slots (RequestError when none is free)."""

    def record_answer(self, interface: str, object_id: str, answer: Any,
                      request: Any = None) -> None:
        """Copy an answer (and what the recording keeps of its request) into the recording."""
