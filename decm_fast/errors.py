"""Exceptions of decm_fast.

Every error the library raises on purpose is a :class:`DecmError`, so a caller (the CLI
among them) catches one type. :class:`~decm_fast.scene.SceneError` (bad input, raised
before any work) is one too; it lives with the scene's validators.
"""

from __future__ import annotations

from enum import Enum


class Failure(str, Enum):
    """Why a solve failed (:attr:`ConvergenceError.reason`). A ``str`` enumeration: a
    reason compares equal to its value and is written to JSON as it."""

    #: the paper's stabilisation diverges (its gap grows while the relative gap stalls)
    DIVERGED = "diverged"
    #: the gap has not improved for many cycles
    STAGNATED = "stagnated"
    #: a gap or residual became NaN or infinite
    NON_FINITE = "non-finite"
    #: the cycle, iteration or contact-iteration limit was reached
    MAX_CYCLES = "max_cycles"
    #: conjugate gradients met a direction of non-positive curvature (the twin-node
    #: operator is not positive definite)
    BREAKDOWN = "breakdown"
    #: the contact states left a rigid-body motion free, or a returned field moves by more
    #: than the domain's size (a rigid-body mode nearly free)
    UNRESTRAINED = "unrestrained"
    #: a twin pair keeps changing state within a load step
    CHATTERING = "chattering"
    #: the cracks still grow after ``max_increments`` changes in one load step
    MAX_INCREMENTS = "max_increments"
    #: a cohesive crack's tip would turn back on its own path (more than 90 deg from its
    #: branch's first direction): the direction rule misread the smooth field there
    TURNED_BACK = "turned_back"
    #: a returned field fails its equilibrium check
    #: (:mod:`decm_fast.analysis.equilibrium`), and no rigid-body mode explains it
    INACCURATE = "inaccurate"
    #: the opening control's load does not move the jumps it advances (every pair tied, or
    #: the load's rate orthogonal to the direction): a control that has no grip, not a
    #: mechanism
    NO_GRIP = "no_grip"

    def __str__(self) -> str:
        return self.value


class DecmError(Exception):
    """The base of every error decm_fast raises on purpose. ``history``: what the run
    measured up to the failure (a record with ``failure_report()``), None where nothing
    ran."""

    history = None


class ConvergenceError(DecmError, RuntimeError):
    """A solve did not converge. ``history`` holds everything measured up to the failure
    (the run's history record); ``reason`` is a :class:`Failure`."""

    def __init__(self, message: str, history, reason: Failure | str):
        super().__init__(message)
        self.history = history
        self.reason = Failure(reason)  # an unknown reason is a programming error


class UnsupportedError(DecmError, RuntimeError):
    """The run reached a combination the code does not solve yet (a crack along an element
    side under the paper's sweeps, say). ``history``: the run's history up to there."""

    def __init__(self, message: str, history=None):
        super().__init__(message)
        self.history = history


class SweepPatternError(DecmError, ValueError):
    """Some discrete element has no Dirichlet data to hold it under the sweep pattern."""


class SingularMatrixError(DecmError, RuntimeError):
    """The matrix to factorize is singular or not positive definite."""


class MeshError(DecmError, RuntimeError):
    """An element could not be meshed as its sizing asks: its constrained segments hold a
    feature far smaller than the sizing (crack pieces meeting at a sliver angle, a vertex
    next to a segment), which the quality mesher refines without bound. ``history``: in a
    cracking run, the run's crack history up to the failure (else None)."""

    def __init__(self, message: str, history=None):
        super().__init__(message)
        self.history = history
