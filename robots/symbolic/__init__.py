r"""Symbolic Euler–Lagrange equations of motion (the one importer of sympy).

Two entry points return the same :class:`EquationsOfMotion`:

* :func:`derive` — from a Denavit–Hartenberg table (or a DH :class:`~robots.Robot`):
  forward kinematics by sympy DH products, centre-of-mass Jacobians ``J_vc_i`` and
  angular Jacobians ``J_ω_i`` (Spong, Hutchinson & Vidyasagar, *Robot Modeling and
  Control*, §7.4)

  .. math::
      D(q) = \sum_i m_i J_{vc_i}^T J_{vc_i} + J_{\omega_i}^T R_i I_i R_i^T J_{\omega_i}
             + \operatorname{diag}(J_{m,i} r_i^2),
      \qquad V(q) = -\sum_i m_i\, g^T p_{c_i}(q),

  where ``J_m r²`` is the reflected motor inertia, exactly as :class:`~robots.Robot`
  (pinocchio's armature) includes it;
* :func:`lagrangian` — from a given inertia matrix ``D(q)`` and potential ``V(q)``
  (for systems that are not serial DH chains: belt drives, closed linkages).

Both then form the Christoffel symbols of the first kind, the Coriolis matrix and
the gravity vector from their definitions,

.. math::
    c_{ijk} = \tfrac12\Big(\frac{\partial d_{kj}}{\partial q_i}
              + \frac{\partial d_{ki}}{\partial q_j}
              - \frac{\partial d_{ij}}{\partial q_k}\Big),\qquad
    C_{kj} = \sum_i c_{ijk}\,\dot q_i,\qquad
    g_k = \frac{\partial V}{\partial q_k},

and ``τ = D q̈ + C q̇ + g`` (the Christoffel formula is written once, in
:mod:`robots.christoffel`). :func:`compile_dynamics` turns the result into plain
Python functions (``sympy.lambdify`` on the ``math`` module with common
sub-expression elimination) that :class:`~robots.lagrangian.LagrangianModel` calls
without any sympy at call time.

Layout: :mod:`.equations` (the result, :func:`lagrangian`, :func:`bodies_energy`),
:mod:`.ring` (exact trigonometric polynomials), :mod:`.derive` (:func:`derive`),
:mod:`.compile` (:func:`compile_dynamics`).
"""

from __future__ import annotations

import sympy as sp

from .compile import CompiledDynamics, compile_dynamics
from .derive import SIMPLIFY_MAX_DOF, derive
from .equations import EquationsOfMotion, bodies_energy, lagrangian

__all__ = [
    "CompiledDynamics",
    "EquationsOfMotion",
    "SIMPLIFY_MAX_DOF",
    "bodies_energy",
    "compile_dynamics",
    "derive",
    "lagrangian",
    "sp",
]
