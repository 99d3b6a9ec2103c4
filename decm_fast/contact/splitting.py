"""A first guess of a load step's pair sets by a splitting method (ADMM), for the Newton
settle of a large interface.

On a dry-joint wall of thousands of pairs, the Newton iterations from the last step's sets
change thousands of pairs at once, and the solutions of such sets swing (the 24 x 24 wall:
no convergence in 100 iterations, each a sparse LU of 35,000 unknowns). The alternating
direction method of multipliers reaches nearly the right sets for the price of solves with
one factorization: with ``w = D u`` the pairs' gaps and slips, ``z`` their admissible copy
and ``y`` the scaled multipliers (the pair forces are ``-rho y``), each iteration

    u  <-  (S + rho D^T D)^-1 (-r0 - rho D^T (y - z))      (one solve, fixed factorization)
    z_n <- max(0, w_n + y_n)                                (no overlap)
    z_t <- ref + shrink(w_t + y_t - ref, mu max(0, -y_n))   (Coulomb, the last normal force)
    y  <-  y + w - z

over-relaxed (``w = RELAX D u + (1 - RELAX) z``). The Coulomb step is a Tresca one with the
bound of the current normal force, so the fixed point is the Coulomb solution; the
iterations stop when the sets read off ``z`` have not changed for :data:`STABLE_READS`
reads, or after :data:`MAX_SPLIT`. Newton then starts from those sets and only polishes:
it alone decides whether every law holds. Measured on the dry-joint walls
(``bench/contact_settles.py``): 6 x 6, 1-5 Newton iterations a step instead of 4-13, the
same answer to 1e-15.
"""

from __future__ import annotations

import logging
import weakref

import numpy as np
import scipy.sparse as sp

from ..errors import SingularMatrixError
from ..solvers.factorization import factorize_any
from .laws import OPEN, SLIP, STICK

log = logging.getLogger(__name__)

SPLIT_MIN_PAIRS = 500  # fewer pairs: Newton alone is cheaper than the splitting's solves
RHO = 0.03  # the penalty, of the median diagonal entry of S (0.01-0.1 measured best)
RELAX = 1.6  # over-relaxation (1.0: 5-13 Newton iterations after 400 on the 6 x 6 wall)
MAX_SPLIT = 400
READ_EVERY = 10  # iterations between reads of the sets
STABLE_READS = 5  # reads that find the same sets: they have settled

# the factorization of S + rho D^T D, per pair problem, while its S stays the same
_FACTORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class Splitting:
    """The splitting's operators for one pair problem: D (gaps and slips of the pairs from
    the pair-system unknowns) and the factorized ``S + rho D^T D`` on the free unknowns."""

    def __init__(self, prob):
        pairs = prob.pairs
        m = len(pairs)
        rows = np.arange(m)
        sign = pairs.sign
        self.S = prob.S
        self.D = sp.csr_matrix(
            (np.concatenate([sign, -sign, np.ones(m), -np.ones(m)]),
             (np.concatenate([rows, rows, m + rows, m + rows]),
              np.concatenate([prob.bn, prob.an, prob.bt, prob.at]))), shape=(2 * m, prob.n))
        S = sp.csr_matrix(prob.S)
        self.rho = RHO * float(np.median(np.abs(S.diagonal())))
        K = (S + self.rho * (self.D.T @ self.D)).tocsr()
        self.free = np.flatnonzero(~prob.held)
        self.K_held = K[self.free][:, np.flatnonzero(prob.held)]
        self.solve = factorize_any(K[self.free][:, self.free])

    @classmethod
    def of(cls, prob) -> Splitting:
        """The splitting of ``prob``, factorized again only after its S changed."""
        got = _FACTORS.get(prob)
        if got is None or got.S is not prob.S:
            got = _FACTORS[prob] = cls(prob)
        return got


def splitting_start(prob, ps, factor: float) -> int:
    """Set the pairs' sets (``ps``, in place) to those the splitting reaches at this load
    factor, with the slip references Newton's step starts from; returns its iterations (0
    where it does not apply: a small interface, or a splitting system that is singular)."""
    pairs = prob.pairs
    m = len(pairs)
    if m < SPLIT_MIN_PAIRS:
        return 0
    try:
        sp_ = Splitting.of(prob)
    except SingularMatrixError:
        return 0
    rho, D, free = sp_.rho, sp_.D, sp_.free
    r0 = prob.r0(factor)
    held = prob.held_values(factor)
    u = np.where(prob.held, held, 0.0)
    rhs_held = sp_.K_held @ held[prob.held]
    live = ~pairs.cohesive | ps.debonded
    mu = pairs.friction
    # where each pair's slip stood at the step's start (an open one: where it is now)
    closed0 = ps.state != OPEN
    ref = np.where(ps.state == SLIP, ps.slip_ref, ps.offset_t)
    if ps.last is not None:
        lam_n, lam_t, gap, slip = ps.last
        ref = np.where(closed0, ref, slip)
        z = np.concatenate([np.maximum(gap, 0.0), np.where(closed0, ref, slip)])
        y = -np.concatenate([lam_n, lam_t]) / rho
    else:
        z = np.concatenate([np.zeros(m), ref])
        y = np.zeros(2 * m)
    bonded = ~live  # tied where they stand: a fixed copy
    last, same, k = None, 0, 0
    for k in range(1, MAX_SPLIT + 1):
        u[free] = sp_.solve((-r0 - rho * (D.T @ (y - z)))[free] - rhs_held)
        w = RELAX * (D @ u) + (1.0 - RELAX) * z
        v = w + y
        bound = mu * np.maximum(-y[:m], 0.0)  # mu N / rho, of the last normal force
        x = v[m:] - ref
        z_n = np.where(bonded, 0.0, np.maximum(v[:m], 0.0))
        z_t = np.where(bonded, ps.offset_t,
                       ref + np.sign(x) * np.maximum(np.abs(x) - bound, 0.0))
        z = np.concatenate([z_n, z_t])
        y = y + w - z
        if k % READ_EVERY == 0:
            eps = 1e-9 * max(float(np.abs(u).max(initial=0.0)), 1e-300)
            sets = np.where(z_n > eps, OPEN, np.where(np.abs(z_t - ref) > eps, SLIP, STICK))
            same = same + 1 if last is not None and (sets == last).all() else 0
            last = sets
            if same >= STABLE_READS:
                break
    eps = 1e-12 * max(float(np.abs(u).max(initial=0.0)), 1e-300)
    z_n, z_t = z[:m], z[m:]
    state = np.where(z_n > eps, OPEN, np.where(np.abs(z_t - ref) > eps, SLIP, STICK))
    state = np.where(live, state, ps.state)
    # Newton's slip references: the step's start for a pair closed then, where it stands
    # for one that closes now
    start = np.where(closed0, ref, z_t)
    move = live & (state != OPEN)
    ps.offset_t = np.where(move, start, ps.offset_t)
    ps.slip_ref = np.where(move, start, ps.slip_ref)
    ps.sense = np.where(live & (state == SLIP), np.where(y[m:] > 0, -1.0, 1.0), ps.sense)
    log.debug("splitting: %d iterations; %d of %d pairs change set", k,
              int((state != ps.state).sum()), m)
    ps.state = state
    return k
