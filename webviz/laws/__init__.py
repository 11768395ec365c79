"""The trajectory laws and their registry: method name -> law.

Every law has the same signature, ``build(spec: LawInput) -> (law, waypoint times, info)``,
and the same metadata (which waypoint modes it offers, which boundary derivatives it accepts,
whether it keeps to the limits by construction). ``plan()`` validates input once, then calls
``build``.
"""

from __future__ import annotations

from ..errors import InvalidInputError
from . import linear, optimal, optimal_jerk, polynomial, scurve, spline, trapezoid
from ._base import Law, LawInput

LAWS: dict[str, Law] = {
    law.name: law
    for law in (
        linear.LAW,
        polynomial.CUBIC,
        polynomial.QUINTIC,
        polynomial.SEPTIC,
        trapezoid.LAW,
        scurve.LAW,
        spline.LAW,
        optimal.LAW,
        optimal_jerk.LAW,
    )
}

#: The method names ``plan()`` accepts, in the order the app lists them.
METHODS: tuple[str, ...] = tuple(LAWS)

__all__ = ["LAWS", "METHODS", "Law", "LawInput", "get_law"]


def get_law(name: str) -> Law:
    try:
        return LAWS[name]
    except (KeyError, TypeError):
        raise InvalidInputError(
            f"unknown method {name!r}; choose one of: {', '.join(METHODS)}"
        ) from None
