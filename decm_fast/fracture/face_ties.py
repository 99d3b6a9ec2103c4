"""The ties of the cohesive face settle, as linear algebra: a tied pair's copies move
together (``u[i] - u[j]`` fixed), and a copy seen in a frame other than its own is bound to
its own unknowns (the bindings of :class:`~decm_fast.contact.pair_frames.CrackFaceProblem`,
rows of the pair system with multipliers of their own).

Ties of copies in one pair each are solved on the ties' null space (:func:`tie_eliminated`);
where three faces meet, a closed cycle of ties makes some bindings redundant, and
:func:`redundant_bindings` names those whose multipliers are held at zero for that pattern
of ties.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..contact.pair_frames import dependent_rows

MAX_CLOSURE = 16  # rounds of gathering a junction's unknowns through its ties


def checked_solve(M: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``M^-1 rhs``, or LinAlgError where M is singular: a singular system (a piece that
    only broken faces would hold) gives no LinAlgError on round-off pivots, but a solution
    that misses its equations."""
    x = np.linalg.solve(M, rhs)
    scale = np.abs(M).max(initial=0.0) * np.abs(x).max(initial=0.0) + np.abs(rhs).max(
        initial=0.0)
    if not np.isfinite(x).all() or np.abs(M @ x - rhs).max(initial=0.0) > 1e-8 * max(
            scale, 1e-300):
        raise np.linalg.LinAlgError
    return x


def tie_basis(n: int, i: np.ndarray, j: np.ndarray):
    """The ties ``u[i] - u[j]`` (-1: a held side) of ``n`` unknowns as a basis ``Z`` (n, r)
    of their null space, each tie's copy ``dep`` (``i``, or ``j`` where ``i`` is held)
    following the other, with ``sign`` (``du[dep] = du[other] + sign * tie``); None where
    an unknown is in two ties (a crack face copy is in one pair)."""
    dep = np.where(i >= 0, i, j)
    other = np.where(i >= 0, j, i)
    is_dep = np.zeros(n, dtype=bool)
    is_dep[dep] = True
    if len(np.unique(dep)) < len(dep) or is_dep[other[other >= 0]].any():
        return None
    keep = np.flatnonzero(~is_dep)
    col = np.full(n, -1, dtype=np.int64)
    col[keep] = np.arange(len(keep))
    rows = np.concatenate([keep, dep[other >= 0]])
    cols = np.concatenate([col[keep], col[other[other >= 0]]])
    Z = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, len(keep)))
    return Z, dep, np.where(i >= 0, 1.0, -1.0)


def projected(J: np.ndarray, Z) -> np.ndarray:
    """``Z^T J Z`` for a sparse ``Z``, dense."""
    return np.asarray((Z.T @ (Z.T @ J).T).T) if Z.shape[1] else np.zeros((0, 0))


def tie_eliminated(J: np.ndarray, i: np.ndarray, j: np.ndarray, rhs: np.ndarray,
                   rhs_tie: np.ndarray, basis=None) -> tuple[np.ndarray, np.ndarray]:
    """The saddle point ``J du + C^T lam = rhs``, ``C du = rhs_tie`` of ties ``du[i] -
    du[j]``, solved on the ties' null space (:func:`tie_basis`): the unknowns are those of
    the pairs that are not tied and one copy of each tied one, some three times fewer than
    the saddle point's (its LU took most of a cohesive run's time) and the system
    symmetric. The forces ``lam`` come from the dependent copies' rows. ``basis``: the
    ties' :func:`tie_basis`, where the caller has it (one per pattern of ties)."""
    basis = tie_basis(len(rhs), i, j) if basis is None else basis
    if basis is None:
        raise np.linalg.LinAlgError  # a copy in two ties: not a crack face's
    Z, dep, sign = basis
    dz = np.zeros(len(rhs))
    dz[dep] = sign * rhs_tie
    A = projected(J, Z)
    dv = checked_solve(A, Z.T @ (rhs - J @ dz)) if len(A) else np.zeros(0)
    du = Z @ dv + dz
    lam = sign * (rhs - J @ du)[dep]  # the dependent copy's row: sign * lam = rhs - J du
    return du, lam


def redundant_bindings(S: np.ndarray, bound: np.ndarray, held: np.ndarray, i: np.ndarray,
                       j: np.ndarray) -> np.ndarray:
    """The binding multipliers ``bound`` (unknowns of S whose rows are the bindings) that
    the ties ``u[i] - u[j]`` (global unknowns; held ones are constants) make redundant:
    around a junction whose pairs are all tied, the bindings of the private frames follow
    from the ties and the other bindings, and the saddle point would be singular. Found on
    the junctions' unknowns only: the bindings projected on the ties' null space, then a
    pivoted QR keeps an independent set (the first pivots); the rest are returned."""
    if not len(bound):
        return bound
    B = S[bound]
    B[:, bound] = 0.0  # the bindings' own columns are the multipliers' (zero block)
    live = ~held
    live[bound] = False
    group = np.zeros(len(live), dtype=bool)
    group[np.flatnonzero((B != 0.0).any(axis=0) & live)] = True
    ii = np.where(i >= 0, i, j)
    jj = np.where(i >= 0, j, i)
    for _ in range(MAX_CLOSURE):  # the ties' other ends: the junction's other copies
        touch = group[ii] | (group[jj] & (jj >= 0))
        more = np.concatenate([ii[touch], jj[touch & (jj >= 0)]])
        more = more[live[more] & ~group[more]]
        if not len(more):
            break
        group[more] = True
    cols = np.flatnonzero(group)
    at = np.full(len(live), -1, dtype=np.int64)
    at[cols] = np.arange(len(cols))
    rows = np.flatnonzero(group[ii] | (group[jj] & (jj >= 0)))
    C = np.zeros((len(rows), len(cols)))
    for end, sign in ((i, 1.0), (j, -1.0)):
        e = end[rows]
        ok = (e >= 0) & (at[np.maximum(e, 0)] >= 0)
        C[np.flatnonzero(ok), at[e[ok]]] += sign
    if len(rows):
        _, sv, vt = np.linalg.svd(C)
        rank = int((sv > 1e-12 * sv.max(initial=0.0)).sum())
        Z = vt[rank:].T
    else:
        Z = np.eye(len(cols))
    return bound[dependent_rows(B[:, cols] @ Z)]


__all__ = ["checked_solve", "projected", "redundant_bindings", "tie_basis", "tie_eliminated"]
