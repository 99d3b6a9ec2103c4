"""The reduced pair system of a large interface, factorized once (again only if the structure
changes, through :meth:`~.problem.PairProblem.update`).

The contact iterations change one pair at a time, and each change changes which pair DOFs are
tied together. Refactorizing the reduced system at every change costs one sparse factorization
per iteration (30 ms at 2,920 pair DOFs). Here the system is factorized once with every pair
tied: that is the bonded structure, always restrained. Each state is then that system with
some ties released.

A released tie splits a group of tied DOFs into components. Every component but the one
holding the group's first DOF gets one more unknown ``w``, its shift. In the group unknowns
``v`` and the shifts ``w`` the energy gives

    [A0   B] [v]   [b_v]          A0 = G0 S G0^T,  B = G0 S Z,  D = Z^T S Z,
    [B^T  D] [w] = [b_w],

where ``G0`` sums the DOFs of each all-tied group and ``Z`` is the indicator of each
split-off component. Eliminating ``v`` with the one factorization of A0 leaves the small
dense system ``W w = b_w - B^T A0^-1 b_v``, with ``W = D - B^T A0^-1 B``.

A component's column of ``A0^-1 B`` is computed once, when the component appears. The
Cholesky factor of W grows by one row when a component appears (one triangular solve) and
loses one when it goes (a rank-one update). So a change costs one solve with A0 and
O(components^2), not a sparse factorization.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SingularMatrixError
from ..kernels import cholesky_delete
from ..solvers.factorization import factorize_any

SINGULAR = 1e-12  # a new pivot of W below this fraction of its diagonal: W is singular
# a pivot of an LU below this fraction of the largest is a round-off zero: its sign is noise
ROUNDOFF_PIVOT = 1e3 * np.finfo(float).eps


class BorderedPairSystem:
    """Solves ``S u = F - r0`` under ties, against one factorization of the all-tied system.

    ``solve`` returns None where it does not apply: a group partly held, more released
    components than ``max_components``, or a singular W (the state may leave a rigid-body
    motion free). The caller then assembles and factorizes the reduced system of that
    state, which also decides whether it is singular."""

    def __init__(self, S, held, group_of, max_components: int):
        n = S.shape[0]
        self.S, self.n, self.held, self.max_components = S, n, held, max_components
        m = int(group_of.max()) + 1 if n else 0
        held_group = np.zeros(m, dtype=bool)
        held_group[group_of[held]] = True
        # a group is held throughout (copies of a supported or driven node) or free
        self.ok = bool((held == held_group[group_of]).all())
        free_group = np.flatnonzero(~held_group)
        row = np.full(m, -1, dtype=np.int64)
        row[free_group] = np.arange(len(free_group))
        free = np.flatnonzero(~held)
        self.G = sp.csr_matrix((np.ones(len(free)), (row[group_of[free]], free)),
                               shape=(len(free_group), n))
        first = np.full(m, n, dtype=np.int64)
        np.minimum.at(first, group_of, np.arange(n))
        self.group_first = first[group_of]  # per DOF: the first DOF of its all-tied group
        # keys of components: (first DOF, size, sum of squared DOFs) identify a subset of a
        # group of at most four copies; packed into one integer while that fits
        self._span = 4 * n * n + 1
        self.ok &= (5 * n + 5) * self._span < 2 ** 62
        self._solve0 = None
        if self.ok:
            try:
                self._solve0 = factorize_any(self.G @ S @ self.G.T)
            except SingularMatrixError:
                self.ok = False
        self.factorizations = 1
        self._reset(64)

    def _reset(self, cap):
        """Forget every released component."""
        self.cap = cap
        self._SZ = np.zeros((self.n, cap))  # per storage slot: S z
        self._Y = np.zeros((self.G.shape[0], cap))  # per storage slot: A0^-1 G0 S z
        self._key = np.full(cap, -1, dtype=np.int64)  # per storage slot; -1: free
        self._L = np.zeros((cap, cap))  # Cholesky factor of W, in factor order
        self._order = np.zeros(cap, dtype=np.int64)  # factor position -> storage slot
        self.k = 0

    def _grow(self):
        cap = 2 * self.cap
        SZ, Y, key, L, order = self._SZ, self._Y, self._key, self._L, self._order
        k = self.k
        self._reset(cap)
        self._SZ[:, :SZ.shape[1]], self._Y[:, :Y.shape[1]] = SZ, Y
        self._key[:len(key)] = key
        self._L[:L.shape[0], :L.shape[1]] = L
        self._order[:len(order)] = order
        self.k = k

    def _drop(self, pos):
        """Remove the component at factor position ``pos``."""
        slot = self._order[pos]
        cholesky_delete(self._L, self.k, pos)
        self._order[pos:self.k - 1] = self._order[pos + 1:self.k].copy()
        self.k -= 1
        self._key[slot] = -1
        self._SZ[:, slot] = 0.0
        self._Y[:, slot] = 0.0

    def _append(self, members, key, comp_sums_of):
        """Add a released component; False when W turns singular."""
        if self.k == self.cap or (self._key >= 0).all():
            self._grow()
        slot = int(np.flatnonzero(self._key < 0)[0])
        sz = np.asarray(self.S[members].sum(axis=0)).ravel()  # S is symmetric: rows slice fast
        y = self._solve0(self.G @ sz)
        gy = self.G.T @ y
        k = self.k
        # W[j, new] = z_j^T S z_new - (S z_j)^T G0^T A0^-1 G0 S z_new for the factor's j
        live = self._order[:k]
        col = comp_sums_of(sz)[live] - (self._SZ.T @ gy)[live]
        diag = sz[members].sum() - sz @ gy
        lrow = sla.solve_triangular(self._L[:k, :k], col, lower=True, check_finite=False) \
            if k else np.zeros(0)
        pivot = diag - lrow @ lrow
        if not pivot > SINGULAR * abs(diag):
            return False
        self._L[k, :k] = lrow
        self._L[k, k] = np.sqrt(pivot)
        self._order[k] = slot
        self._key[slot] = key
        self._SZ[:, slot] = sz
        self._Y[:, slot] = y
        self.k += 1
        return True

    def solve(self, root, off, F, r0, held_values):
        """Pair displacements for the ties summarised by ``root`` and ``off`` (each DOF's
        tie component and its offset from the component's first DOF), or None."""
        if not self.ok:
            return None
        # the components split off their all-tied group: those without the group's first DOF
        released = ~self.held & (root != root[self.group_first])
        comp_root = root[released]
        order = np.argsort(comp_root, kind="stable")
        dofs = np.flatnonzero(released)[order]
        n_dofs = len(dofs)
        starts = np.flatnonzero(np.diff(comp_root[order], prepend=-1)) if n_dofs else \
            np.zeros(0, dtype=np.int64)
        if len(starts) > self.max_components:
            return None
        sizes = np.diff(np.append(starts, n_dofs))
        keys = ((dofs[starts] * 5 + sizes) * self._span
                + np.add.reduceat(dofs * dofs, starts)) if n_dofs else starts

        def comp_sums_of(x):  # per storage slot: the sum of x over the slot's component
            out = np.zeros(self.cap)
            if n_dofs:
                stored = slot_of >= 0
                out[slot_of[stored]] = np.add.reduceat(x[dofs], starts)[stored]
            return out

        # which stored components are still released; forget the others
        stored = np.flatnonzero(self._key >= 0)
        by_key = stored[np.argsort(self._key[stored])]
        at = np.searchsorted(self._key[by_key], keys)
        hit = (at < len(by_key)) & (self._key[by_key[np.minimum(at, len(by_key) - 1)]] == keys) \
            if len(by_key) else np.zeros(len(keys), dtype=bool)
        slot_of = np.full(len(keys), -1, dtype=np.int64)
        slot_of[hit] = by_key[at[hit]]
        current = np.zeros(self.cap, dtype=bool)
        current[slot_of[hit]] = True
        for pos in np.flatnonzero(~current[self._order[:self.k]])[::-1]:
            self._drop(int(pos))
        for c in np.flatnonzero(~hit):
            members = dofs[starts[c]:starts[c] + sizes[c]]
            if not self._append(members, keys[c], comp_sums_of):
                self._reset(self.cap)
                return None
            slot_of[c] = self._order[self.k - 1]
        cvec = np.where(self.held, held_values, off)
        rhs = F - r0 - self.S @ cvec
        x0 = self._solve0(self.G @ rhs)
        w_slot = np.zeros(self.cap)
        if self.k:
            b = comp_sums_of(rhs) - self._SZ.T @ (self.G.T @ x0)
            live = self._order[:self.k]
            Lk = self._L[:self.k, :self.k]
            y = sla.solve_triangular(Lk, b[live], lower=True, check_finite=False)
            w_slot[live] = sla.solve_triangular(Lk, y, lower=True, trans="T",
                                                check_finite=False)
        u = cvec + self.G.T @ (x0 - self._Y @ w_slot)
        if n_dofs:
            u[dofs] += np.repeat(w_slot[slot_of], sizes)
        return u


def permutation_sign(p: np.ndarray) -> int:
    """The sign (+1, -1) of the permutation ``p``: (-1)^(n - cycles)."""
    seen = np.zeros(len(p), dtype=bool)
    cycles = 0
    for i in range(len(p)):
        if not seen[i]:
            cycles += 1
            j = i
            while not seen[j]:
                seen[j] = True
                j = p[j]
    return -1 if (len(p) - cycles) % 2 else 1


REFINEMENTS = 2  # iterative refinement steps of a pair system's LU solve


def lu_solve_signed(A, b) -> tuple[np.ndarray, int]:
    """``A^-1 b`` by LU, and the sign of ``det A`` (from U's diagonal and the
    permutations; 0 where a pivot is at round-off, :data:`ROUNDOFF_PIVOT` of the largest);
    raises :class:`SingularMatrixError` on a zero pivot.

    The solution is refined (:data:`REFINEMENTS` steps, each kept only where it lowers the
    residual): the softening settle solves for the whole displacement, not its change, and
    a yielded rigid pair's penalty spring (1e3 times S's largest diagonal) makes the LU's
    backward error, eps |A| |x|, a force of 0.1-0.3 N on the Eindhoven walls, above their
    tolerance (1e-8 of 9e6 N): Newton's iterations then stalled there. The residual ``b -
    A x`` from the sparse product is exact to eps |A_ij x_j|, a thousandth of that."""
    if sp.issparse(A):
        try:
            lu = spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A")
        except RuntimeError as e:
            raise SingularMatrixError(str(e)) from None
        d = lu.U.diagonal()
        sign = permutation_sign(lu.perm_r) * permutation_sign(lu.perm_c)
        solve = lu.solve
    else:
        if not len(b):
            return np.zeros(np.shape(b)), 1
        lu, piv = sla.lu_factor(np.asarray(A), check_finite=False)
        d = np.diag(lu)
        sign = -1 if int((piv != np.arange(len(piv))).sum()) % 2 else 1

        def solve(v):
            return sla.lu_solve((lu, piv), v, check_finite=False)
    if (d == 0).any():
        raise SingularMatrixError("a zero pivot in the softening pair system")
    x = refined(A, b, solve)
    if (np.abs(d) <= ROUNDOFF_PIVOT * np.abs(d).max()).any():
        # a pivot at round-off is a zero whose sign is noise (a prism between frictional
        # platens at rest has one: -1.7e-5 against pivots of 1e10), so the determinant's
        # sign says nothing of a limit point
        return x, 0
    return x, sign * (-1 if int((d < 0).sum()) % 2 else 1)


def refined(A, b, solve) -> np.ndarray:
    """``solve(b)`` improved by iterative refinement with the LU's ``solve``; a step that
    does not lower the residual's norm (per right-hand side) is not taken."""
    x = solve(b)
    r = b - A @ x
    norm = np.linalg.norm(r, axis=0)
    for _ in range(REFINEMENTS):
        if not np.isfinite(x).all() or not norm.any():
            break
        x_new = x + solve(r)
        r_new = b - A @ x_new
        better = np.linalg.norm(r_new, axis=0) < norm
        if not better.any():
            break
        x = np.where(better, x_new, x)
        r = np.where(better, r_new, r)
        norm = np.linalg.norm(r, axis=0)
    return x


def platen_triplets(at_pairs: np.ndarray, own: np.ndarray) -> tuple:
    """The entries of S (rows, columns, values) in the platens' rows and columns, after the
    ``n_p`` pair DOFs: ``at_pairs`` (n_p, k) the reactions at the pair DOFs to each
    platen's unit motion, ``own`` (k, k) their sums over each platen. Both halves of the
    off-diagonal block: S is made symmetric by averaging."""
    n_p, k = at_pairs.shape
    cols = n_p + np.arange(k)
    pairs = np.arange(n_p)
    rows = np.concatenate([np.repeat(pairs, k), np.tile(cols, n_p), np.repeat(cols, k)])
    cols_ = np.concatenate([np.tile(cols, n_p), np.repeat(pairs, k), np.tile(cols, k)])
    return rows, cols_, np.concatenate([at_pairs.ravel(), at_pairs.ravel(), own.ravel()])



def slip_coupling(pairs, at, bt, n: int, forces, closed, slip, gain) -> tuple:
    """``N`` (n x k) placing each of the ``k`` slipping pairs' tangential forces on its
    pair DOFs (+ on b at ``bt``, - on a at ``at``), and ``D L``: the rows of the tie-force
    operator ``forces`` of those pairs' normal ties, times the pair's sign and ``gain``,
    so that ``f = D L (S u + r0 - N f)`` is each slipping force at ``gain`` times its
    normal force."""
    p = np.flatnonzero(slip)
    k = len(p)
    N = sp.csr_matrix((np.concatenate([np.ones(k), -np.ones(k)]),
                       (np.concatenate([bt[p], at[p]]), np.tile(np.arange(k), 2))),
                      shape=(n, k))
    row = np.cumsum(closed) - 1  # each closed pair's normal tie
    return N, sp.diags(gain[p] * pairs.sign[p]) @ forces[row[p]]


def coupled_matrix(G, S, N, DL, sparse: bool, symmetric: bool = False):
    """The pair system in the free tie groups (``G`` summing each one's DOFs) and the
    slipping forces ``f`` of :func:`slip_coupling`:

        [ G S G^T       -G N     ]
        [ -D L S G^T   I + D L N ]

    (the groups' equilibrium, and ``f = D L (S u + r0 - N f)``); sparse or dense as
    ``S``, which need not be ``symmetric`` (a dense symmetric S: ``S G^T`` as ``(G S)^T``,
    the contact Newton settle's products, whose round-off its pinned runs were made with)."""
    k = N.shape[1]
    if sparse:
        return sp.bmat([[(G @ S @ G.T).tocsr(), -(G @ N)],
                        [-(DL @ S @ G.T), sp.identity(k) + DL @ N]], format="csc")
    SG = np.asarray(G @ S).T if symmetric else np.asarray(G @ np.asarray(S).T).T  # S G^T
    return np.block([[np.asarray(G @ SG), -(G @ N).toarray()],
                     [-np.asarray(DL @ SG), np.eye(k) + (DL @ N).toarray()]])
