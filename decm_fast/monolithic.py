"""The reference solve: one global mesh (twin nodes merged), assembled and factorized once."""

from __future__ import annotations

import logging
import time

import numpy as np

from .assembly import Model
from .factor import SingularMatrixError, factorize

log = logging.getLogger(__name__)


def solve_monolithic(model: Model) -> tuple[np.ndarray, dict]:
    """Displacements (2N,) of the assembled problem, with reactions and timings."""
    t0 = time.perf_counter()
    K = model.global_stiffness()
    f = model.global_load()
    t1 = time.perf_counter()
    free = ~model.fixed
    Kff = K[free][:, free]
    ub = model.fixed_values
    try:
        factor = factorize(Kff)
    except SingularMatrixError as e:
        raise SingularMatrixError("the assembled stiffness is singular: some part of the "
                                  f"domain is not held by the supports ({e})") from None
    t2 = time.perf_counter()
    u = np.zeros(model.n_dofs)
    u[~free] = ub[~free]
    # prescribed displacements move to the right-hand side
    ff = f[free] - (K[free][:, ~free] @ ub[~free] if ub.any() else 0.0)
    uf = factor(ff)
    # one step of iterative refinement: with stiffness contrasts of 1e6 the Cholesky round-off
    # otherwise shows as a 1e-7 defect in the equilibrium of the reactions
    uf += factor(ff - Kff @ uf)
    u[free] = uf
    reactions = K @ u - f
    reactions[free] = 0.0
    t3 = time.perf_counter()
    if not np.isfinite(u).all():  # pragma: no cover - a factorized SPD matrix gives finite u
        raise FloatingPointError("the monolithic solve produced non-finite displacements")
    log.info("monolithic: %d DOFs (%d free), factor %.3f s, solve %.3f s",
             model.n_dofs, int(free.sum()), t2 - t1, t3 - t2)
    return u, {"reactions": reactions, "timings": {"assemble": t1 - t0, "factor": t2 - t1,
                                                   "solve": t3 - t2},
               "factorizations": 1}
