"""Preconditioned conjugate gradients with injected operators, and its history.

``apply``, ``precondition`` and ``dot`` are passed in, so the same loop runs on one process
(numpy's dot) and over MPI ranks (a dot product reduced over the ranks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError, Failure
from .history import History


@dataclass
class KrylovHistory(History):
    """Preconditioned CG on the twin-node problem. CG has no twin-node gap (the twin nodes
    are one unknown); its ``gaps`` are the relative preconditioned residuals
    ``sqrt(r.z / r0.z0)`` after every iteration."""

    condition: float = float("nan")  # estimate of cond(M^-1 S) from the CG coefficients

    measure = "relative preconditioned residual"

    def as_dict(self) -> dict:
        return {**super().as_dict(), "condition_estimate": self.condition}

    def report(self) -> list:
        return [("CG iterations", f"{self.iterations} (cond ~ {self.condition:.3g})"),
                ("final residual", f"{self.final_gap:.2e} (tol {self.tol:g})")]


def pcg(apply, precondition, b, tol, max_iter, history: KrylovHistory, dot=np.dot,
        progress=None, x0=None):
    """Preconditioned conjugate gradients, stopping on the preconditioned residual relative
    to that of ``b``; every iteration's residual goes to ``history``. ``x0`` is a first
    guess (the solution before a local change of the model, say): the tolerance still
    refers to ``b``, so a good guess saves iterations and changes nothing else."""
    if x0 is None:
        x = np.zeros_like(b)
        r = b.copy()
        z = precondition(r)
        rz = dot(r, z)
        rz0 = rz
    else:
        x = x0.copy()
        rz0 = dot(b, precondition(b))
        r = b - apply(x)
        z = precondition(r)
        rz = dot(r, z)
        if rz0 > 0 and math.sqrt(max(rz, 0.0) / rz0) < tol:
            history.gaps.append(math.sqrt(max(rz, 0.0) / rz0))
            return x
    if rz0 <= 0:
        return x
    p = z.copy()
    alphas, betas = [], []
    for k in range(1, max_iter + 1):
        q = apply(p)
        pq = dot(p, q)
        if not (pq > 0 and math.isfinite(pq)):
            raise ConvergenceError(f"conjugate gradients broke down at iteration {k} (p.Sp = "
                                   f"{pq:.3g}): the twin-node operator is not positive definite",
                                   history, Failure.BREAKDOWN)
        alpha = rz / pq
        x += alpha * p
        r -= alpha * q
        z = precondition(r)
        rz_new = dot(r, z)
        rel = math.sqrt(max(rz_new, 0.0) / rz0)
        history.gaps.append(rel)
        alphas.append(alpha)
        if progress is not None:
            progress(k, rel)
        if not math.isfinite(rel):
            raise ConvergenceError(f"conjugate gradients: non-finite residual at iteration {k}",
                                   history, Failure.NON_FINITE)
        if rel < tol:
            break
        beta = rz_new / rz
        betas.append(beta)
        rz = rz_new
        p = z + beta * p
    else:
        raise ConvergenceError(f"conjugate gradients did not reach tol = {tol:g} in {max_iter} "
                               f"iterations (residual {history.gaps[-1]:.3g})", history,
                               Failure.MAX_CYCLES)
    history.condition = lanczos_condition(alphas, betas)
    return x


def lanczos_condition(alphas, betas) -> float:
    """cond(M^-1 S) from the Lanczos tridiagonal matrix that CG builds on the way."""
    n = len(alphas)
    if n == 0:
        return float("nan")
    T = np.zeros((n, n))
    for i in range(n):
        T[i, i] = 1.0 / alphas[i] + (betas[i - 1] / alphas[i - 1] if i > 0 else 0.0)
        if i + 1 < n and i < len(betas):
            T[i, i + 1] = T[i + 1, i] = math.sqrt(betas[i]) / alphas[i]
    ev = np.linalg.eigvalsh(T)
    return float(ev[-1] / ev[0]) if ev[0] > 0 else float("inf")
