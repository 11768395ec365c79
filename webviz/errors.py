"""The few exceptions webviz raises on purpose.

Every message names the quantity, the index, the value and the limit it broke, so a user can fix
the input without reading code: ``vmax[2] = -1.0 must be > 0``.
"""


class WebvizError(Exception):
    """Base class of every error webviz raises deliberately."""


class InvalidInputError(WebvizError, ValueError):
    """An argument has the wrong shape, type or value (NaN, out of range, malformed file)."""


class InfeasibleError(WebvizError):
    """The request is well formed but cannot be met (too short a duration, an unreachable pose)."""


class UnreachableError(InfeasibleError):
    """A pose or tool position the arm cannot reach within its joint limits."""


class NotConvergedError(WebvizError):
    """An iterative solver stopped without meeting its tolerance."""


class LimitError(InfeasibleError):
    """A planned motion breaks a limit of the robot or of the plan somewhere along it.

    ``violations`` lists every excess (``webviz.verdict.Violation``), ``trajectory`` is the
    motion that breaks them (``plan(..., on_violation="report")`` returns it instead).
    """

    def __init__(self, message: str, violations=(), trajectory=None):
        super().__init__(message)
        self.violations = tuple(violations)
        self.trajectory = trajectory


class SingularityError(InfeasibleError):
    """A motion that would need unbounded joint speed: it passes through a singularity."""


def counted(message: str) -> str:
    """A message for people who count waypoints from 1 (the app's list, a waypoint file's
    rows): the API's index notation ``waypoints[3]`` becomes ``waypoint 4`` and
    ``waypoints[3, 1]`` ``waypoint 4, value 2``."""
    import re

    def one(m: re.Match) -> str:
        k = int(m.group(1)) + 1
        return (
            f"waypoint {k}" if m.group(2) is None else f"waypoint {k}, value {int(m.group(2)) + 1}"
        )

    return re.sub(r"waypoints\[(\d+)(?:,\s*(\d+))?\]", one, message)
