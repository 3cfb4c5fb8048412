"""Errors: bad user input (files, parameters, requests), and a computation stopped."""
from collections.abc import Callable

StopCheck = Callable[[], bool]  # polled during a computation; True stops it


class PlannerInputError(ValueError):
    """A user input is invalid; the message names the thing and the problem.

    The CLI prints it as one line and exits non-zero; the node turns it into a
    failed response. It is never raised for a bug in the planner itself.
    """

    def __init__(self, subject: str, problem: str) -> None:
        super().__init__(f'{subject}: {problem}')
        self.subject = subject
        self.problem = problem


class PlanningStopped(RuntimeError):
    """A computation was stopped by its caller (cancel or time budget) before the end."""
