"""Exceptions of decm_fast."""

from __future__ import annotations


class ConvergenceError(RuntimeError):
    """A solve did not converge. ``history`` holds everything measured up to the failure
    (the run's history record); ``reason`` is one of:

    - ``"diverged"``: the paper's stabilisation diverges (its gap grows while the relative
      gap stalls);
    - ``"stagnated"``: the gap has not improved for many cycles;
    - ``"non-finite"``: a gap or residual became NaN or infinite;
    - ``"max_cycles"``: the cycle, iteration or contact-iteration limit was reached;
    - ``"breakdown"``: conjugate gradients met a direction of non-positive curvature (the
      twin-node operator is not positive definite);
    - ``"unrestrained"``: the contact states left a rigid-body motion free, or a returned
      field moves by more than the domain's size (a rigid-body mode nearly free);
    - ``"chattering"``: a twin pair keeps changing state within a load step;
    - ``"max_increments"``: the cracks still grow after ``max_increments`` changes in one
      load step;
    - ``"unsupported"``: the run reached a state the code does not solve yet (a crack along
      an element side);
    - ``"inaccurate"``: a returned field fails its equilibrium check
      (:mod:`decm_fast.analysis.equilibrium`), and no rigid-body mode explains it.
    """

    REASONS = ("diverged", "stagnated", "non-finite", "max_cycles", "breakdown",
               "unrestrained", "chattering", "max_increments", "unsupported", "inaccurate")

    def __init__(self, message: str, history, reason: str):
        if reason not in self.REASONS:  # pragma: no cover - a programming error
            raise ValueError(f"unknown failure reason {reason!r}")
        super().__init__(message)
        self.history = history
        self.reason = reason


class SweepPatternError(ValueError):
    """Some discrete element has no Dirichlet data to hold it under the sweep pattern."""


class SingularMatrixError(RuntimeError):
    """The matrix to factorize is singular or not positive definite."""


class MeshError(RuntimeError):
    """An element could not be meshed as its sizing asks: its constrained segments hold a
    feature far smaller than the sizing (crack pieces meeting at a sliver angle, a vertex
    next to a segment), which the quality mesher refines without bound. ``history``: in a
    cracking run, the run's crack history up to the failure (else None)."""

    def __init__(self, message: str, history=None):
        super().__init__(message)
        self.history = history
