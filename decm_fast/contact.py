"""Contact at the twin nodes: Mode I / Mode II detection, Coulomb friction, debonding.

Section 2.1 of the paper, on the twin pairs of the relaxed sides (see
:mod:`decm_fast.interfaces`).

1. **Condensation, once.** The structure is solved with every pair DOF prescribed, by
   the chosen method (``decm`` sweeps, ``decm-fast``, ``decm-direct`` or ``monolithic``). A
   unit displacement of each pair DOF, and the loads, give the reactions there: the
   Dirichlet-to-Neumann map ``r = S u_P + r0``, which is exact and linear. The pair DOFs stay
   Dirichlet for the whole run, so no element factorization is redone, whatever the pairs do.
2. **Contact, per load step, on the pairs only** (dense and small). Start from the previous
   step's state and forces; compute the relative displacements of all pairs; then change
   **one pair at a time**:
   - first the compenetrating pair with the largest overlap, which is aligned (Mode II):
     constrained normal to the interface and, while it sticks, along it;
   - then a closed pair in tension, which opens (Mode I, no force);
   - then a cohesive pair past its strength, which debonds for good;
   - then a sticking pair past Coulomb, which slips, with the tangential force at mu|n|
     opposing the slip;
   - then a slipping pair whose slip reverses, which sticks again.

   The balancing tangential force of the slipping pairs follows the reaction by bisection,
   ``f <- (f + mu |n| sign) / 2``, until ``|reaction - balancing| <= tol``. All relative
   displacements are recomputed after every change. The constrained pair problem is solved
   exactly, which is the fixed point the paper's bisection between imposed displacement and
   balancing force converges to.
3. **Field, per step.** One solve with the pair displacements prescribed gives the whole
   field, the stresses and the reactions.

A pair that keeps changing state (chattering), or a step that does not settle, raises
:class:`~decm_fast.errors.ConvergenceError` with the per-pair history.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from threadpoolctl import threadpool_limits

from .assembly import Model, _dofs
from .errors import ConvergenceError
from .factor import SingularMatrixError, factorize_any
from .interfaces import Pairs
from .linear import linear_solver, reactions
from .pair_system import BorderedPairSystem

log = logging.getLogger(__name__)

BONDED, STICK, SLIP, OPEN = 0, 1, 2, 3
STATE_NAMES = ("bonded", "stick", "slip", "open")
CONDENSE_BLOCK = 256  # pair DOFs condensed per batch of structural solves
DENSE_LIMIT = 1500  # pair DOFs above which the reduced pair system is sparse
BORDER_MAX = 800  # released tie components handled against the all-tied factorization
BORDER_MIN = 200  # pair DOFs below which refactorizing the small dense system is cheaper
MAX_CHANGES = 40  # changes of one pair within one step: beyond, it does not settle
MAX_FLIPS = 3  # changes of one pair straight back to its previous state, nothing else moving


@dataclass
class ContactHistory:
    """Every state change of every pair, and the iterations of every step."""

    tol: float
    changes: list = field(default_factory=list)  # (step, iteration, pair, from, to, measure)
    iterations: list = field(default_factory=list)  # per step

    @property
    def final_gap(self) -> float:
        return 0.0

    def pair_history(self, pair: int) -> list:
        return [c for c in self.changes if c[2] == pair]

    def as_dict(self) -> dict:
        return {"method": "contact", "tol": self.tol, "iterations_per_step": self.iterations,
                "changes": [{"step": s, "iteration": i, "pair": p, "from": STATE_NAMES[a],
                             "to": STATE_NAMES[b], "measure": m}
                            for s, i, p, a, b, m in self.changes[-200:]]}


class PairProblem:
    """The contact problem condensed onto the pairs: ``S u + r0(factor) = contact forces``."""

    def __init__(self, model: Model, pairs: Pairs, method: str, tol: float, inner_tol: float,
                 max_cycles: int, comm=None):
        self.pairs = pairs
        an, at, bn, bt = pairs.dofs()
        self.P = np.unique(np.concatenate([an, at, bn, bt]))
        pos = np.full(model.n_dofs, -1, dtype=np.int64)
        pos[self.P] = np.arange(len(self.P))
        self.an, self.at, self.bn, self.bt = pos[an], pos[at], pos[bn], pos[bt]
        # pair DOFs that a support or displacement control already holds keep that value
        self.held = model.fixed[self.P]
        self.held_full = model.fixed_values[self.P]
        self.held_const = model.at(0.0).fixed_values[self.P] if model.constant is not None \
            else np.zeros(len(self.P))
        fixed = model.fixed.copy()
        fixed[self.P] = True  # pair DOFs prescribed in every structural solve
        self.model = replace(model, fixed=fixed)
        t0 = time.perf_counter()
        self.solver = linear_solver(self.model, method, tol, inner_tol, max_cycles, comm)
        t1 = time.perf_counter()
        n = len(self.P)
        # With the pair DOFs prescribed, the structure falls apart into its bonded groups of
        # elements, and a unit displacement moves only its own group: one solve condenses one
        # pair DOF of every group at once, so the solves number the most pair DOFs of a group,
        # not all of them. Blocks of columns keep memory at n_dofs x CONDENSE_BLOCK.
        group = _bonded_groups(model.mesh)[self.P // 2]
        count = np.bincount(group)
        column = np.full((len(count), int(count.max(initial=0))), -1, dtype=np.int64)
        column[group, _rank_within(group)] = np.arange(n)  # column[g, k]: the k-th pair DOF of group g
        zero_f = [np.zeros_like(f) for f in model.element_f]
        rows = np.arange(n)
        self.condensing_solves = column.shape[1]
        si, sj, sv = [], [], []
        for lo in range(0, column.shape[1], CONDENSE_BLOCK):
            ks = range(lo, min(column.shape[1], lo + CONDENSE_BLOCK))
            units = np.zeros((model.n_dofs, len(ks)))
            for j, k in enumerate(ks):
                units[self.P[column[:, k][column[:, k] >= 0]], j] = 1.0
            R = self._reactions_many(self.solver.solve_many(units), zero_f)
            for j, k in enumerate(ks):
                c = column[group, k]  # the unit that moved each row's group in this solve
                ok = c >= 0
                si.append(rows[ok])
                sj.append(c[ok])
                sv.append(R[ok, j])
        S = sp.csr_matrix((np.concatenate(sv), (np.concatenate(si), np.concatenate(sj))),
                          shape=(n, n)) if n else sp.csr_matrix((0, 0))
        # S couples the pair DOFs of a group only: dense while small, else sparse, so the
        # reduced system of a large masonry-like scene (every side relaxed) stays sparse
        self.sparse = n > DENSE_LIMIT
        self.S = 0.5 * (S + S.T) if self.sparse else (0.5 * (S + S.T)).toarray()
        self._reduced_key = None
        self.reduced_factorizations = 0
        # a large interface: one factorization of the all-tied system, states as released ties
        self.border = None
        self.bordered_iterations = 0
        if BORDER_MAX > 0 and n >= BORDER_MIN:
            all_tied, _ = _tie_groups(n, np.concatenate([self.an, self.at]),
                                      np.concatenate([self.bn, self.bt]), np.zeros(2 * len(pairs)))
            self.border = BorderedPairSystem(self.S, self.held,
                                             np.unique(all_tied, return_inverse=True)[1].ravel(),
                                             BORDER_MAX)
            self.reduced_factorizations += self.border.factorizations
        self.r0_full = self._r0(model)
        self.r0_const = self._r0(model.at(0.0)) if model.constant is not None else \
            np.zeros(n)
        self.timings = {"factor": t1 - t0, "condense": time.perf_counter() - t1}

    def _reactions_many(self, U, element_f):
        m = self.model
        gm = m.mesh
        want = np.zeros(m.n_dofs, dtype=bool)
        want[self.P] = True
        R = np.zeros((m.n_dofs, U.shape[1]))
        for e, ids in enumerate(gm.local_to_global):
            d = _dofs(ids)
            if want[d].any():
                R[d] += m.element_K[e] @ U[d] - element_f[e][:, None]
        return R[self.P]

    def _r0(self, model: Model) -> np.ndarray:
        """Reactions at the pairs under ``model``'s loads with the pairs held at zero."""
        values = np.where(model.fixed, model.fixed_values, 0.0)
        u = self.solver.solve(model.element_f, model.point_f, values)
        return reactions(self.model, u, model.element_f, model.point_f, self.P)[self.P]

    def r0(self, factor: float) -> np.ndarray:
        return self.r0_const + factor * (self.r0_full - self.r0_const)

    def held_values(self, factor: float) -> np.ndarray:
        return self.held_const + factor * (self.held_full - self.held_const)

    # ------------------------------------------------------------------ one constrained solve
    def solve(self, state, offset_t, friction_force, r0, held):
        """Displacements and pair forces for the given states (stick/bonded: both directions
        tied; slip: normal tied, tangential force given; open: free); ``held`` are the values
        of the pair DOFs that supports or displacement control prescribe."""
        n = len(self.P)
        closed = state != OPEN
        tied_t = (state == STICK) | (state == BONDED)
        # ties u[j] = u[i] + o: the normal of every closed pair, then the tangent of the tied
        tie_i = np.concatenate([self.an[closed], self.at[tied_t]])
        tie_j = np.concatenate([self.bn[closed], self.bt[tied_t]])
        tie_o = np.concatenate([np.zeros(int(closed.sum())), offset_t[tied_t]])
        F = np.zeros(n)
        slip = state == SLIP
        np.add.at(F, self.bt[slip], friction_force[slip])
        np.add.at(F, self.at[slip], -friction_force[slip])
        root, off = _tie_groups(n, tie_i, tie_j, tie_o)
        u = None if self.border is None else self.border.solve(root, off, F, r0, held)
        if u is not None:
            self.bordered_iterations += 1
        else:
            u = self._grouped_solve(root, off, F, r0, held)
            if u is None:
                return None
        R = self.S @ u + r0 - F  # what the ties must supply
        # where a support or the displacement control holds both copies, it takes the force:
        # the tie carries none, so such a pair never opens or slips
        free_tie = ~(self.held[tie_i] & self.held[tie_j])
        lam = np.zeros(len(tie_i))
        lam[free_tie] = _tie_forces(n, tie_i[free_tie], tie_j[free_tie], R)
        # per pair, in (n, t): force on b, relative displacement of b from a
        n_closed = int(closed.sum())
        lam_n = np.zeros(len(state))
        lam_n[closed] = lam[:n_closed] * self.pairs.sign[closed]
        lam_t = friction_force * slip
        lam_t[tied_t] = lam[n_closed:]
        gap = self.pairs.sign * (u[self.bn] - u[self.an])
        slip_t = u[self.bt] - u[self.at]
        return u, lam_n, lam_t, gap, slip_t

    def _grouped_solve(self, root, off, F, r0, held):
        """Assemble and factorize (again whenever the tie pattern changes) the system in the tie
        groups."""
        n = len(self.P)
        _, T = np.unique(root, return_inverse=True)
        m = int(T.max()) + 1 if n else 0
        # a group holding a supported or driven DOF has its value
        known = np.zeros(m, dtype=bool)
        value = np.zeros(m)
        known[T[self.held]] = True
        value[T[self.held]] = held[self.held] - off[self.held]
        So = self.S @ off
        solve_free, A_fk = self._reduced(T, m, known)
        rhs = np.bincount(T, weights=F - r0 - So, minlength=m)[~known] - A_fk @ value[known]
        v = value.copy()
        try:
            v[~known] = solve_free(rhs)
        except (np.linalg.LinAlgError, SingularMatrixError):
            return None
        return v[T] + off

    def _reduced(self, T, m, known):
        """Factorized G S G^T on the free tie groups, G summing the positions of each group.

        It depends on the tie pattern only, so the friction bisection, which changes the
        slipping forces and not the states, reuses it."""
        key = (T.tobytes(), known.tobytes())
        if key == self._reduced_key:
            return self._reduced_value
        self.reduced_factorizations += 1
        n = len(T)
        G = sp.csr_matrix((np.ones(n), (T, np.arange(n))), shape=(m, n))
        free = np.flatnonzero(~known)
        if self.sparse:
            A = (G @ self.S @ G.T).tocsr()
            A_ff, A_fk = A[free][:, free], A[free][:, np.flatnonzero(known)]
        else:
            A = np.asarray((G @ (G @ self.S).T).T)
            A_ff, A_fk = A[np.ix_(free, free)], A[np.ix_(free, known)]
        try:
            f = factorize_any(A_ff)
        except SingularMatrixError:
            f = _raise_singular
        self._reduced_key, self._reduced_value = key, (f, A_fk)
        return f, A_fk


def _raise_singular(b):
    raise SingularMatrixError("the reduced pair system is singular")


def _bonded_groups(gm) -> np.ndarray:
    """Per node: the group of elements it belongs to, elements joined by shared nodes."""
    n_e = len(gm.local_to_global)
    nodes = np.concatenate(gm.local_to_global)
    elems = np.repeat(np.arange(n_e), [len(x) for x in gm.local_to_global])
    graph = sp.coo_matrix((np.ones(len(nodes)), (elems, n_e + nodes)),
                          shape=(n_e + gm.n_nodes, n_e + gm.n_nodes))
    _, label = connected_components(graph, directed=False)
    return label[n_e:]


def _tie_forces(n, ii, jj, R):
    """Force of each tie (on its b side; the opposite on a) from the net forces R it must
    supply. Where a position is in one tie only, that tie's force is R there; ties that share
    positions (cross points where several relaxed sides meet) get the least-squares forces."""
    lam = np.zeros(len(ii))
    if not len(ii):
        return lam
    count = np.bincount(np.concatenate([ii, jj]), minlength=n)
    alone_b = count[jj] == 1
    alone_a = (count[ii] == 1) & ~alone_b
    lam[alone_b] = R[jj[alone_b]]
    lam[alone_a] = -R[ii[alone_a]]
    rest = np.flatnonzero(~(alone_a | alone_b))
    if len(rest):
        # the shared positions also carry the forces already fixed by the other ties
        done = np.flatnonzero(alone_a | alone_b)
        known = np.zeros(n)
        np.add.at(known, jj[done], lam[done])
        np.add.at(known, ii[done], -lam[done])
        lam[rest] = _shared_tie_forces(n, ii[rest], jj[rest], R - known)
    return lam


def _shared_tie_forces(n, ii, jj, R):
    """Least-squares forces of ties that share positions, ``B lam = R`` with B the signed
    incidence of ties on positions. The ties fall apart into small clusters (the copies of
    one cross point), solved as stacks of equal-shaped pseudo-inverses."""
    graph = sp.coo_matrix((np.ones(len(ii)), (ii, jj)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    pos = np.unique(np.concatenate([ii, jj]))
    # clusters numbered 0.., positions and ties ranked within their cluster
    cl_of_pos = np.unique(label[pos], return_inverse=True)[1].ravel()
    n_cl = int(cl_of_pos.max()) + 1
    local = np.full(n, -1, dtype=np.int64)
    local[pos] = _rank_within(cl_of_pos)
    cl_of_tie = cl_of_pos[np.searchsorted(pos, ii)]
    tie_local = _rank_within(cl_of_tie)
    n_pos = np.bincount(cl_of_pos, minlength=n_cl)
    n_tie = np.bincount(cl_of_tie, minlength=n_cl)
    lam = np.zeros(len(ii))
    shapes = np.unique(np.column_stack([n_pos, n_tie]), axis=0)
    for np_, nt in shapes:
        members = np.flatnonzero((n_pos == np_) & (n_tie == nt))
        index = np.full(n_cl, -1, dtype=np.int64)
        index[members] = np.arange(len(members))
        t = np.flatnonzero(index[cl_of_tie] >= 0)
        B = np.zeros((len(members), np_, nt))
        np.add.at(B, (index[cl_of_tie[t]], local[jj[t]], tie_local[t]), 1.0)
        np.add.at(B, (index[cl_of_tie[t]], local[ii[t]], tie_local[t]), -1.0)
        p = pos[index[cl_of_pos] >= 0]
        rhs = np.zeros((len(members), np_))
        rhs[index[cl_of_pos[np.searchsorted(pos, p)]], local[p]] = R[p]
        x = np.linalg.pinv(B) @ rhs[:, :, None]
        lam[t] = x[index[cl_of_tie[t]], tie_local[t], 0]
    return lam


def _rank_within(group):
    """Position of each entry within its group, in the order of the entries."""
    order = np.argsort(group, kind="stable")
    start = np.concatenate([[0], np.cumsum(np.bincount(group))])
    rank = np.empty(len(group), dtype=np.int64)
    rank[order] = np.arange(len(group)) - start[group[order]]
    return rank


def _tie_groups(n, ii, jj, oo):
    """Union of tied positions: u[j] = u[i] + o. Returns each position's root (the smallest
    position of its group) and its offset from the root; a redundant tie in a cycle is
    consistent or ignored."""
    graph = sp.coo_matrix((np.ones(len(ii)), (ii, jj)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    first = np.full(n, n, dtype=np.int64)
    np.minimum.at(first, label, np.arange(n))
    root = first[label]
    off = np.zeros(n)
    known = root == np.arange(n)
    # groups are small (two to four copies of a node), so a few sweeps over the ties reach
    # every position from its root
    while True:
        fwd = known[ii] & ~known[jj]
        off[jj[fwd]] = off[ii[fwd]] + oo[fwd]
        known[jj[fwd]] = True
        bwd = known[jj] & ~known[ii]
        off[ii[bwd]] = off[jj[bwd]] - oo[bwd]
        known[ii[bwd]] = True
        if not (fwd.any() or bwd.any()):
            return root, off


def solve_contact(model: Model, pairs: Pairs, method: str, tol: float, inner_tol: float,
                  max_cycles: int, progress=None, comm=None):
    """Incremental contact solve; returns the last step's field and everything recorded."""
    scene = model.scene
    t0 = time.perf_counter()
    prob = PairProblem(model, pairs, method, tol, inner_tol, max_cycles, comm)
    t1 = time.perf_counter()
    n_p = len(pairs)
    state = np.where(pairs.cohesive, BONDED, STICK)  # at rest, closed, nothing has slipped
    debonded = np.zeros(n_p, dtype=bool)
    offset_t = np.zeros(n_p)
    friction_force = np.zeros(n_p)
    slip_ref = np.zeros(n_p)  # where each slipping pair's current slip started
    thickness = scene.analysis.thickness
    history = ContactHistory(tol=tol)
    steps, fields, pair_records = [], [], []
    count = scene.steps.count
    t_contact = t_field = 0.0
    for k in range(1, count + 1):
        factor = k / count
        r0 = prob.r0(factor)
        held = prob.held_values(factor)
        tc = time.perf_counter()
        it, changes, flips = 0, np.zeros(n_p, dtype=np.int64), np.zeros(n_p, dtype=np.int64)
        last = (-1, -1, -1)  # the previous change: pair, from, to
        # the iterations work on small dense and sparse systems, where BLAS threads cost
        # more in waking up than they save (a 6 x 6 wall: 23.6 s with two, 9.0 s with one)
        with threadpool_limits(limits=1, user_api="blas"):
            while True:
                it += 1
                sol = prob.solve(state, offset_t, friction_force, r0, held)
                if sol is None:
                    raise ConvergenceError(
                        f"step {k}: with {int((state == OPEN).sum())} of {n_p} pairs open, part "
                        "of the structure is no longer held (the contact constraints left a "
                        "rigid-body motion free)", history, "unrestrained")
                u, lam_n, lam_t, gap, slip_t = sol
                uscale = max(float(np.abs(u).max(initial=0.0)), 1e-300)
                # forces are judged against the interface forces (the reactions with the pairs
                # held, only while the interface carries nothing yet)
                fscale = max(float(np.abs(lam_n).max(initial=0.0)),
                             float(np.abs(lam_t).max(initial=0.0))) or \
                    max(float(np.abs(r0).max(initial=0.0)), 1e-300)
                ftol = tol * fscale
                # the balancing tangential forces of slipping pairs follow the reactions, by
                # bisection; a slip reversal is judged only once they balance, since a force left
                # over from an earlier normal force can push a pair at the friction limit backwards
                target = pairs.friction * np.maximum(lam_n, 0.0) * np.sign(friction_force)
                slip = state == SLIP
                miss = np.abs(friction_force - target) * slip
                balanced = miss.max(initial=0.0) <= ftol
                change = _next_change(state, debonded, gap, lam_n, lam_t, slip_t, slip_ref,
                                      pairs, thickness, uscale, fscale, tol, reversals=balanced)
                if change is None:
                    if balanced:
                        break
                    friction_force[slip] = 0.5 * (friction_force[slip] + target[slip])
                else:
                    p, new, measure = change
                    history.changes.append((k, it, int(p), int(state[p]), new, float(measure)))
                    if state[p] == BONDED:
                        debonded[p] = True
                    if new == STICK:
                        offset_t[p] = slip_t[p]
                    elif new == SLIP:
                        friction_force[p] = pairs.friction[p] * max(lam_n[p], 0.0) * np.sign(
                            lam_t[p])
                        slip_ref[p] = slip_t[p]
                    # a pair that undoes its own change while nothing else moved flips back and
                    # forth (chattering); one that keeps changing as its neighbours settle does not
                    flips[p] += last == (p, new, state[p])
                    last = (p, int(state[p]), new)
                    state[p] = new
                    changes[p] += 1
                    if changes[p] > MAX_CHANGES or flips[p] > MAX_FLIPS:
                        raise ConvergenceError(
                            f"step {k}: pair {p} at {pairs.points[p].round(6).tolist()} changed "
                            f"state {changes[p]} times, {flips[p]} of them straight back "
                            "(chattering); its history is in .history", history, "chattering")
                if it >= max_cycles:
                    raise ConvergenceError(f"step {k}: the contact state did not settle in "
                                           f"{max_cycles} iterations", history, "max_cycles")
        history.iterations.append(it)
        t_contact += time.perf_counter() - tc
        slip_ref = np.where(state == SLIP, slip_t, slip_ref)
        # the whole field, with the pair displacements prescribed
        tf = time.perf_counter()
        mk = model.at(factor)
        values = np.where(model.fixed, mk.fixed_values, 0.0)
        values[prob.P] = u
        field_u = prob.solver.solve(mk.element_f, mk.point_f, values)
        t_field += time.perf_counter() - tf
        fields.append(field_u)
        counts = {name: int((state == s).sum()) for s, name in enumerate(STATE_NAMES)}
        counts["debonded"] = int(debonded.sum())
        rec = {"state": state.copy(), "debonded": debonded.copy(), "gap": gap.copy(),
               "slip": slip_t.copy(), "normal_force": -lam_n.copy(),
               "tangential_force": lam_t.copy()}
        pair_records.append(rec)
        steps.append({"step": k, "factor": factor, "iterations": it, "counts": counts})
        if progress is not None:
            progress(k, 0.0)
        log.info("step %d/%d (factor %.3g): %d iterations; %s", k, count, factor, it,
                 ", ".join(f"{v} {n}" for n, v in counts.items() if v))
    info = {"steps": steps, "fields": fields, "pairs": pair_records, "history": history,
            "solver": prob.solver, "problem": prob,
            "ranks": prob.solver.sub.comm.size if hasattr(prob.solver, "sub") else 1,
            "timings": {"factor": prob.timings["factor"], "condense": prob.timings["condense"],
                        "contact": t_contact, "solve": t_field, "setup": t1 - t0}}
    return fields[-1], info


def _next_change(state, debonded, gap, lam_n, lam_t, slip_t, slip_ref, pairs, thickness, uscale,
                 fscale, tol, reversals=True):
    """The one change to make now (pair, new state, measure), or None when all laws hold.

    Among the contact laws the largest violation goes first, whatever its kind, each measured
    against the scale of its quantity (gaps and slips against the largest displacement,
    forces against the largest force): a tiny overlap must not jump ahead of a pair far past
    its friction limit, or pairs at the edge of contact flip back and forth while the rest
    of the interface is still far from settled. Debonding, which cannot be undone, waits
    until the contact laws hold. ``reversals=False`` leaves slip reversals unjudged (the
    friction forces are still being balanced)."""
    if not len(state):
        return None
    contact = ~pairs.cohesive | debonded
    closed_contact = contact & ((state == STICK) | (state == SLIP))
    none = np.full(len(state), -np.inf)
    # compenetration of an open pair: align it (Mode II), the largest overlap first
    over = np.where((state == OPEN) & (gap < 0), -gap / uscale, none)
    # a closed contact pair in tension opens (Mode I: no force)
    tension = np.where(closed_contact & (lam_n < 0), -lam_n / fscale, none)
    # Coulomb: a sticking pair whose tangential force exceeds mu |n| slips
    excess = np.where(contact & (state == STICK),
                      (np.abs(lam_t) - pairs.friction * np.maximum(lam_n, 0.0)) / fscale, none)
    # a slipping pair whose slip runs along its friction force (lam_t on b) sticks again
    wrong = np.where((state == SLIP) & reversals,
                     (slip_t - slip_ref) * np.sign(lam_t) / uscale, none)
    laws = np.stack([over, tension, excess, wrong])
    kind, p = np.unravel_index(np.argmax(laws), laws.shape)
    if laws[kind, p] > tol:
        return int(p), (STICK, OPEN, SLIP, STICK)[kind], float(laws[kind, p])
    # a cohesive pair past its strength debonds, for good (the nodal relaxation of Fig. 6)
    area = pairs.length * thickness
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.fmax(np.where(lam_n < 0, -lam_n, 0.0) / (area * pairs.tensile),
                        np.abs(lam_t) / (area * pairs.shear))
    ratio = np.where((state == BONDED) & (ratio > 1.0 + 1e-12), ratio, -np.inf)
    if ratio.max(initial=-np.inf) > 0:
        p = int(np.argmax(ratio))
        return p, STICK, float(ratio[p])
    return None
