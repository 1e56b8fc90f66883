"""Cartesian motions: straight tool lines (:func:`lin`) and arcs (:func:`circ`).

Modules: :mod:`~planner.cartesian.geometry` (one :class:`LinePath`, one
:class:`ArcPath`, vectorised slerp), :mod:`~planner.cartesian.follow`
(warm-started IK along the samples; raise/damp policies),
:mod:`~planner.cartesian.continuous` (the exact continuation of ``"slow"``),
:mod:`~planner.cartesian.deviation` (how far the joint spline leaves the path),
:mod:`~planner.cartesian.motions` (``lin``/``circ``: validate, solve, refine,
retime), :mod:`~planner.cartesian.scene_check` (the certified collision check of
the result in a ``robots.Scene``).
"""

from .follow import solve_cartesian
from .geometry import ArcPath, LinePath, arc_geometry
from .motions import MAX_GRID, MAX_SAMPLES, circ, lin
from .samples import CartesianSamples

__all__ = [
    "MAX_GRID",
    "MAX_SAMPLES",
    "ArcPath",
    "CartesianSamples",
    "LinePath",
    "arc_geometry",
    "circ",
    "lin",
    "solve_cartesian",
]
