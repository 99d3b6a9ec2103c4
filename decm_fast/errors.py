"""Exceptions of decm_fast."""

from __future__ import annotations


class ConvergenceError(RuntimeError):
    """The stabilisation did not converge: it diverged, produced a non-finite value, or ran
    out of cycles. ``history`` holds every gap measured up to the failure, ``reason`` is one
    of ``"diverged"``, ``"non-finite"`` or ``"max_cycles"``."""

    def __init__(self, message: str, history, reason: str):
        super().__init__(message)
        self.history = history
        self.reason = reason


class SweepPatternError(ValueError):
    """Some discrete element has no Dirichlet data to hold it under the sweep pattern."""
