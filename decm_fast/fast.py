"""``method="decm-fast"``: the twin-node problem by BDDC-preconditioned conjugate gradients,
and ``method="decm-direct"``: the same condensed problem assembled and factorized.

Both solve exactly the problem the paper's stabilisation solves (continuity of displacements
and equilibrium of forces at every twin node, each element factorized once), so they return
the same answer; they converge where the paper's sweeps do not, and in a number of
iterations that does not grow with the number of elements.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits

from .assembly import Model
from .errors import ConvergenceError
from .factor import factorize
from .substructure import Substructure

log = logging.getLogger(__name__)


@dataclass
class KrylovHistory:
    """Preconditioned CG on the twin-node problem: the residual after every iteration."""

    tol: float
    residuals: list = field(default_factory=list)  # sqrt(r.z / r0.z0) per iteration
    condition: float = float("nan")  # estimate of cond(M^-1 S) from the CG coefficients
    method: str = "decm-fast"

    @property
    def iterations(self) -> int:
        return len(self.residuals)

    @property
    def gaps(self) -> list:
        return self.residuals

    @property
    def final_gap(self) -> float:
        return float(self.residuals[-1]) if self.residuals else 0.0

    def as_dict(self) -> dict:
        return {"method": self.method, "tol": self.tol, "residuals": self.residuals,
                "iterations": self.iterations, "condition_estimate": self.condition}


def pcg(apply, precondition, b, tol, max_iter, dot=np.dot, progress=None, history=None):
    """Preconditioned conjugate gradients, stopping on the relative preconditioned residual."""
    x = np.zeros_like(b)
    r = b.copy()
    z = precondition(r)
    rz = dot(r, z)
    rz0 = rz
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
                                   history, "breakdown")
        alpha = rz / pq
        x += alpha * p
        r -= alpha * q
        z = precondition(r)
        rz_new = dot(r, z)
        rel = math.sqrt(max(rz_new, 0.0) / rz0)
        history.residuals.append(rel)
        alphas.append(alpha)
        if progress is not None:
            progress(k, rel)
        if not math.isfinite(rel):
            raise ConvergenceError(f"conjugate gradients: non-finite residual at iteration {k}",
                                   history, "non-finite")
        if rel < tol:
            break
        beta = rz_new / rz
        betas.append(beta)
        rz = rz_new
        p = z + beta * p
    else:
        raise ConvergenceError(f"conjugate gradients did not reach tol = {tol:g} in {max_iter} "
                               f"iterations (residual {history.residuals[-1]:.3g})", history,
                               "max_cycles")
    history.condition = _lanczos_condition(alphas, betas)
    return x


def _lanczos_condition(alphas, betas):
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


def solve_decm_fast(model: Model, tol: float, max_iter: int, progress=None,
                    direct: bool = False, comm=None) -> tuple[np.ndarray, dict]:
    """Condense every element onto its twin nodes, solve the twin-node problem, recover."""
    # The work is many small dense products and small factorizations, batched over the
    # elements: threaded BLAS only adds overhead there (measured 2.7x slower at 32 x 32),
    # while the elements themselves run in parallel.
    with threadpool_limits(limits=1, user_api="blas"):
        return _solve(model, tol, max_iter, progress, direct, comm)


def _solve(model, tol, max_iter, progress, direct, comm):
    t0 = time.perf_counter()
    sub = Substructure(model, comm=comm)
    g = sub.condensed_rhs()
    t1 = time.perf_counter()
    history = KrylovHistory(tol=tol, method="decm-direct" if direct else "decm-fast")
    if sub.n_gamma == 0:
        x = np.zeros(0)
    elif direct:
        x = factorize(sub.assembled())(g)
    else:
        x = pcg(sub.apply, sub.precondition, g, tol, max_iter, dot=sub.dot, progress=progress,
                history=history)
    t2 = time.perf_counter()
    u = sub.recover(x)
    t3 = time.perf_counter()
    if not np.isfinite(u).all():  # pragma: no cover - guarded by pcg
        raise ConvergenceError("non-finite displacements", history, "non-finite")
    log.info("%s: %d types for %d elements, %d twin-node DOFs, %d iterations (cond ~ %.3g)",
             history.method, len(sub.types), len(sub.elements), sub.n_gamma,
             history.iterations, history.condition)
    types = sub.comm.allreduce(len(sub.types))  # summed over ranks
    return u, {"history": history, "factorizations": types, "ranks": sub.comm.size,
               "timings": {"factor": t1 - t0, "solve": t3 - t1, "iterate": t2 - t1,
                           "recover": t3 - t2}}
