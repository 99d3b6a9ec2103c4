"""The history protocol: what a solve measured, iteration by iteration, as one typed record.

Every method's history has the same fields: ``method`` and ``tol``; ``gaps``, the method's
convergence measure after each iteration (``measure`` says what it is); ``iterations``, an
int; ``final_gap``, the largest gap left at the end; and ``converged``, whether that is
within ``tol``. A solve that does not converge raises
:class:`~decm_fast.errors.ConvergenceError` carrying its history, so a history returned with
a result has ``converged`` true, but it is computed from the measured gaps, never assumed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class History:
    """Base of the histories of every method."""

    method: str
    tol: float
    gaps: list = field(default_factory=list)

    measure = "relative gap"

    @property
    def iterations(self) -> int:
        return len(self.gaps)

    @property
    def final_gap(self) -> float:
        """The largest gap left at the end (0 before the first iteration)."""
        return float(self.gaps[-1]) if self.gaps else 0.0

    @property
    def converged(self) -> bool:
        return self.final_gap <= self.tol

    def as_dict(self) -> dict:
        """The history as ``summary.json`` shows it."""
        return {"method": self.method, "tol": self.tol, "measure": self.measure,
                "iterations": self.iterations, "gaps": list(self.gaps),
                "final_gap": self.final_gap, "converged": self.converged}

    def report(self) -> list:
        """(label, text) rows for the command line's table."""
        return [("iterations", str(self.iterations)),
                ("final gap", f"{self.final_gap:.2e} (tol {self.tol:g}; {self.measure})")]

    def failure_report(self) -> list:
        """Lines that show where a failed solve stood."""
        return ["  last gaps: " + ", ".join(f"{g:.2e}" for g in self.gaps[-8:])] \
            if self.gaps else []


@dataclass
class DirectHistory(History):
    """A direct solve: no iterations; its one gap is the normwise backward error
    ``|A x - b| / (|A| |x| + |b|)`` (max norms) of the factorized system, measured after
    the solve."""

    measure = "normwise backward error"

    @property
    def iterations(self) -> int:
        return 0

    def report(self) -> list:
        return [("backward error", f"{self.final_gap:.2e} (tol {self.tol:g})")]


def backward_error(A, x, b, norm_A: float) -> float:
    """Normwise backward error of ``A x = b`` (max norms, worst column of a block)."""
    if not len(b):
        return 0.0
    num = np.abs(b - A @ x).max(axis=0)
    den = norm_A * np.abs(x).max(axis=0) + np.abs(b).max(axis=0)
    # no load and no displacement: nothing to be wrong about
    err = np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
    return float(np.max(err, initial=0.0))


def max_row_sum(A) -> float:
    """``|A|`` in the max norm (largest absolute row sum) of a sparse or dense matrix."""
    if A.shape[0] == 0:
        return 0.0
    return float(abs(A).sum(axis=1).max())
