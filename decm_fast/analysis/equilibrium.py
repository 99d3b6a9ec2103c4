"""The equilibrium check of every field a run returns.

For a step's field ``u``, ``r = K u - f`` is assembled element by element
(:meth:`~decm_fast.model.Model.reactions`). At the supports and driven DOFs ``r`` is the
reaction. Everywhere else it must vanish, except where several copies of one node meet
(twin pairs of relaxed sides, crack faces): the copies carry equal and opposite pair forces,
so ``r`` summed over the copies of each node must vanish. The **residual** is the largest
such sum, relative to the step's **force scale**: the largest applied nodal load, or the
largest force the prescribed displacements exert on the free DOFs (``K u_p``), whichever is
larger. Neither depends on the solution, so a field that a free rigid mode has blown up
(a frictionless block that no contact force can balance, two point supports 1e-13 m apart)
cannot hide its residual behind its own size.

A field that moves by more than the domain's size ends the run with
:class:`~decm_fast.errors.ConvergenceError` ``"unrestrained"`` (a rigid-body mode the
supports barely hold, which the factorizations' rank test let through: small strains do not
describe it, in equilibrium or not); a residual above :func:`bound` (a multiple of the
method's ``tol``) with ``"inaccurate"``. Every step's residual goes into the step table and
``summary.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConvergenceError, Failure
from ..model.loads import restricted
from ..solvers import SOLVERS

# The bound on the residual is the method's ``residual_factor`` times its tol
# (:class:`~decm_fast.solvers.Solver`: 1,000; the paper's scheme 20,000), never below the
# floor. Measured on the shipped scenes with every method (docs/validation/equilibrium.md):
# the direct solves 1e-15 to 3e-10, and 8.8e-9 with a contrast of 1e6 (round-off: internal
# forces far above the applied ones); decm-fast up to 9.3 tol; the paper's scheme up to
# 116 tol on the shipped scenes and 2,900 tol on a 12-row column, its test being the gap of
# the twin displacements. A field a rigid mode or a stopped solve spoils is off by 1e-2 and more.
FLOOR = 1e-6


@dataclass(frozen=True)
class Equilibrium:
    """One field's equilibrium: the residual (relative to ``scale``), the force scale (N),
    the bound it is held to, and the field's largest displacement (m)."""

    residual: float
    scale: float
    bound: float
    umax: float

    def holds(self, size: float) -> bool:
        """Whether the field is in equilibrium and moves by at most ``size`` (m, the
        domain's): small strains do not describe a body moved further than its own size,
        which is what a rigid-body mode that the supports barely hold gives."""
        return bool(self.residual <= self.bound and self.umax <= size)


def bound(tol: float, factor: float = 1000.0) -> float:
    """The largest residual a run with tolerance ``tol`` may return, for a method whose
    ``residual_factor`` is ``factor``."""
    return max(factor * float(tol), FLOOR)


def equilibrium(model, loads, u: np.ndarray, supports: np.ndarray, tables, tol: float,
                factor: float = 1000.0) -> Equilibrium:
    """The equilibrium of the field ``u`` of ``model`` under ``loads``, with ``supports``
    the values the model prescribes (its supports and driven edges, zero elsewhere) and
    ``tables`` the material state of the step."""
    fixed = model.fixed
    gm = model.mesh
    if gm.copy_of is not None:  # copies of a node: their forces are summed
        group = (2 * gm.copy_of[:, None] + np.arange(2)[None, :]).ravel()
        n = 2 * (int(gm.copy_of.max()) + 1 if len(gm.copy_of) else 0)
        held = np.bincount(group, weights=fixed.astype(float), minlength=n) > 0

    def largest(v):
        """The largest |v| off the supports (summed over the copies of each node). ``v`` is
        this check's own array, overwritten: the check runs while the solver still holds
        its factors, and its temporaries made the peak memory of a 64 x 64 run."""
        if gm.copy_of is None:  # no node has copies: nothing to sum
            return float(np.abs(v, out=v).max(where=~fixed, initial=0.0))
        return float(np.abs(np.bincount(group, weights=v, minlength=n)[~held])
                     .max(initial=0.0))

    # the field, and the prescribed values where there are any, in one pass over the
    # elements: K [u, u_p]
    held_values = restricted(supports, fixed)  # (no copy where it is so already)
    driving = bool(held_values.any())
    Ku = model.reactions(np.column_stack([u, held_values]) if driving else u, None,
                         tables=tables)
    del held_values
    f = model.global_load(loads)
    if driving:
        r, driven = Ku[:, 0], largest(Ku[:, 1])
    else:
        r, driven = Ku, 0.0
    r -= f
    worst = largest(r)
    applied = largest(f)
    scale = max(applied, driven)
    if scale > 0:
        residual = worst / scale
    else:  # nothing loads the model: only the zero field is in equilibrium
        residual = 0.0 if worst == 0 else float("inf")
    del Ku, r, f
    finite = bool(np.isfinite(u).all())
    if not finite:
        residual = float("inf")
    # the largest |u| without an array of |u|
    umax = max(float(u.max(initial=0.0)), -float(u.min(initial=0.0))) if finite \
        else float("inf")
    return Equilibrium(residual, scale, bound(tol, factor), umax)


def verified(step, model, options, history):
    """The load step ``step`` (a :class:`~.records.LoadStep` of ``model``, solved with the
    solver ``options``) with its :class:`Equilibrium`, or :class:`ConvergenceError` (with
    ``history``) when its residual is above the bound."""
    factor = SOLVERS[options.method].residual_factor
    # the step's prescribed values: the model's at the supports (a contact step's hold the
    # pairs' displacements too, off the supports, which the check leaves out)
    eq = equilibrium(model, step.loads, step.u, step.prescribed, step.tables, options.tol,
                     factor)
    size = float(max(model.scene.grid.extent))
    if eq.holds(size):
        return replace(step, equilibrium=eq)
    what = f"step {step.step}: the returned field"
    if not eq.umax <= size:
        raise ConvergenceError(
            f"{what} moves by {eq.umax:.3g} m, more than the domain's {size:.3g} m (its "
            f"equilibrium residual is {eq.residual:.3g} of the force scale {eq.scale:.3g} N): "
            "the supports leave a rigid-body mode free or nearly so, or the loads are far "
            "beyond small strains", history, Failure.UNRESTRAINED)
    raise ConvergenceError(
        f"{what} is not in equilibrium (residual {eq.residual:.3g} of the force scale "
        f"{eq.scale:.3g} N, bound {eq.bound:.3g}): the solve did not reach its tolerance",
        history, Failure.INACCURATE)
