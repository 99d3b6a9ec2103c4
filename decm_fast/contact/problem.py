"""The structure condensed onto its twin pairs, and the constrained solve of the pairs.

The structure is solved with every pair DOF prescribed, by the chosen method. A unit
displacement of each pair DOF, and the loads, give the reactions there: the exact, linear
Dirichlet-to-Neumann map ``r = S u_P + r0``. The pair DOFs stay Dirichlet for the whole run:
no element factorization is redone, whatever the pairs do. When the model changes
(:meth:`PairProblem.update`) the solver refactorizes the changed elements and the bonded
groups holding them are condensed again; or S stays and the change comes in as a load
(:meth:`PairProblem.set_correction`: an effective law's secant iterations keep S).

A platen (an edge moving as one in a component under a given resultant) is one more
unknown, after the pair DOFs, never tied: its column of S the reactions to its unit motion,
its row of ``r0`` its reactions with everything held at zero less its force.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import SingularMatrixError
from ..mesh import Pairs
from ..model import Loads, Model
from ..scene import SolverOptions
from ..solvers import Update, make_solver
from ..solvers.factorization import factorize_any, factorize_lu
from .laws import BONDED, OPEN, SLIP, STICK
from .pair_laws import PairLaws
from .pair_system import (
    BorderedPairSystem,
    coupled_matrix,
    lu_solve_signed,
    platen_triplets,
    slip_coupling,
)
from .ties import bonded_groups, rank_within, tie_force_operator, tie_groups

CONDENSE_BLOCK = 256  # pair DOFs condensed per batch of structural solves
DENSE_LIMIT = 1500  # pair DOFs above which the reduced pair system is sparse
BORDER_MAX = 800  # released tie components handled against the all-tied factorization
BORDER_MIN = 200  # pair DOFs below which refactorizing the small dense system is cheaper


@dataclass
class PairSolution:
    """The pairs under given states: pair-DOF displacements ``u``; per pair the normal force
    ``lam_n`` on copy b (positive in compression along the pair normal), the tangential
    force ``lam_t`` on b, the normal gap (b from a, positive open) and the tangential slip."""

    u: np.ndarray
    lam_n: np.ndarray
    lam_t: np.ndarray
    gap: np.ndarray
    slip_t: np.ndarray
    # the load factor's change an indirect control took (PairProblem.solve_linear)
    dfactor: float = 0.0


class PairProblem:
    """The contact problem condensed onto the pairs: ``S u + r0(factor) = contact forces``."""

    def __init__(self, model: Model, pairs: Pairs, options: SolverOptions, comm=None,
                 remeshed=None):
        """``remeshed``: ``(solver, elements)``, the pair solver of an earlier model of the
        same scene and the elements meshed again since; it moves to this model and keeps
        every other element's factorization (:meth:`~decm_fast.solvers.Solver.remesh`)."""
        self.model = model
        self.pairs = pairs
        # the material state the solver factorized and S was condensed at (its reactions are
        # taken in that state, whatever state the model has gone on to)
        self.tables = model.tables()
        self._keys = self._element_keys()
        self.correction, self.r_correction = None, 0.0  # the extra force of set_correction
        an, at, bn, bt = pairs.dofs()
        self.P = np.unique(np.concatenate([an, at, bn, bt]))
        pos = np.full(model.n_dofs, -1, dtype=np.int64)
        pos[self.P] = np.arange(len(self.P))
        self.an, self.at, self.bn, self.bt = pos[an], pos[at], pos[bn], pos[bt]
        # pair DOFs that a support or displacement control already holds keep that value
        # the pair system's unknowns: the pair DOFs, then one per platen
        self.n = len(self.P) + len(model.platens)
        extra = np.zeros(len(model.platens))
        self.held = np.concatenate([model.fixed[self.P], extra.astype(bool)])
        self.held_full = np.concatenate([model.prescribed()[self.P], extra])
        self.held_const = np.concatenate([model.prescribed(0.0)[self.P], extra])
        fixed = model.fixed.copy()
        fixed[self.P] = True  # pair DOFs prescribed in every structural solve
        t0 = time.perf_counter()
        if remeshed is None:
            self.solver = make_solver(model, options, fixed=fixed, comm=comm)
        else:
            self.solver, elements = remeshed
            self.solver.remesh(model, elements, fixed=fixed)
        t1 = time.perf_counter()
        # With the pair DOFs prescribed, the structure falls apart into its bonded groups of
        # elements, and a unit displacement moves only its own group: one solve condenses one
        # pair DOF of every group at once, so the solves number the most pair DOFs of a group,
        # not all of them.
        node_group = bonded_groups(model.mesh)
        self.group = node_group[self.P // 2]
        # a void element (no nodes) is in no group
        self.element_group = np.array([node_group[ids[0]] if len(ids) else -1
                                       for ids in model.mesh.local_to_global])
        self.condensing_solves = 0
        # the entries (rows, columns, values) of S, each in the rows of one bonded group
        self._S_entries = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0))
        self._condense(np.unique(self.group))
        self.reduced_factorizations = self.bordered_iterations = 0
        self._pattern_key = None
        self._reduced_system()
        self._loads_at_pairs()
        self.timings = {"factor": t1 - t0, "condense": time.perf_counter() - t1}
        # the pairs' softening laws, None where no interface softens (the settles then run
        # as they always did); a caller with its own pairs' laws sets them (PairLaws)
        self.laws = PairLaws.from_scene(model.scene, pairs, model.thickness, model.mesh)

    def _condense(self, groups: np.ndarray) -> None:
        """The entries of S in the rows and columns of the pair DOFs of ``groups``, by unit
        displacements; the other groups' entries stay. Blocks of columns keep memory at
        n_dofs x CONDENSE_BLOCK."""
        n = self.n
        mine = np.flatnonzero(np.isin(self.group, groups))
        group = self.group[mine]
        count = np.bincount(group)
        column = np.full((len(count), int(count.max(initial=0))), -1, dtype=np.int64)
        column[group, rank_within(group)] = mine  # column[g, k]: the k-th pair DOF of group g
        self.condensing_solves += column.shape[1]
        si, sj, sv = [], [], []
        for lo in range(0, column.shape[1], CONDENSE_BLOCK):
            ks = range(lo, min(column.shape[1], lo + CONDENSE_BLOCK))
            units = np.zeros((self.model.n_dofs, len(ks)))
            for j, k in enumerate(ks):
                units[self.P[column[:, k][column[:, k] >= 0]], j] = 1.0
            R = self.model.reactions(self.solver.solve_many(units, self.P), None, dofs=self.P,
                                     tables=self._factorized_tables())
            for j, k in enumerate(ks):
                c = column[group, k]  # the unit that moved each row's group in this solve
                ok = c >= 0
                si.append(mine[ok])
                sj.append(c[ok])
                sv.append(R[mine[ok], j])
        keep = ~np.isin(self.group[self._S_entries[0]], groups)
        self._S_entries = tuple(np.concatenate([old[keep], *new]) for old, new in
                                zip(self._S_entries, (si, sj, sv)))
        rows, cols, vals = (np.concatenate(e) for e in zip(self._S_entries,
                                                           self._platen_entries()))
        S = sp.csr_matrix((vals, (rows, cols)), shape=(n, n)) if n else sp.csr_matrix((0, 0))
        # S couples the pair DOFs of a group only: dense while small, else sparse, so the
        # reduced system of a large masonry-like scene (every side relaxed) stays sparse
        self.sparse = n > DENSE_LIMIT
        self.S = 0.5 * (S + S.T) if self.sparse else (0.5 * (S + S.T)).toarray()

    def _platen_entries(self) -> tuple:
        """The entries of S in the platens' rows and columns: the reactions to each
        platen's unit motion (every pair DOF held at zero), at the pair DOFs and summed
        over each platen. Solved again whenever any group is condensed again (a platen's
        edge may cross several groups; it is one solve per platen)."""
        m = self.model
        k = len(m.platens)
        if not k:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
        self.condensing_solves += k
        R = m.reactions(self.solver.solve_many(m.platen_field(np.eye(k))), None,
                        tables=self._factorized_tables())
        return platen_triplets(R[self.P], m.platen_forces(R))

    def _reduced_system(self) -> None:
        """A large interface: one factorization of the all-tied system, states as released
        ties; a small one: the reduced system factorized per tie pattern, on demand."""
        n = self.n
        self._reduced_key = None
        self.border = None
        if BORDER_MAX > 0 and n >= BORDER_MIN:
            all_tied, _ = tie_groups(n, np.concatenate([self.an, self.at]),
                                     np.concatenate([self.bn, self.bt]),
                                     np.zeros(2 * len(self.pairs)))
            self.border = BorderedPairSystem(self.S, self.held,
                                             np.unique(all_tied, return_inverse=True)[1].ravel(),
                                             BORDER_MAX)
            self.reduced_factorizations += self.border.factorizations

    def _loads_at_pairs(self) -> None:
        """The reactions at the pairs held at zero, under the full and the constant loads."""
        self.r0_full, self.r0_const = self._r0(1.0), (
            self._r0(0.0) if self.model.has_constant_loads else np.zeros(self.n))

    def _r0(self, factor: float) -> np.ndarray:
        """Reactions at the pairs under the loads at ``factor`` with the pairs held at zero."""
        m = self.model
        # a pair DOF the displacement control also drives has its value in the pairs' u
        # (held_values) and S u adds its effect (counted twice, a head joint reaching a
        # driven edge left its top copies out of equilibrium)
        prescribed, n_p = m.prescribed(factor).copy(), len(self.P)
        prescribed[self.P] = 0.0
        r = self._held_reactions(m.loads(factor), prescribed)
        r[n_p:n_p + len(m.platens)] -= [p.force(factor) for p in m.platens]
        return r

    def _held_reactions(self, loads: Loads, prescribed: np.ndarray) -> np.ndarray:
        """The reactions (``K u - f``, in the factorized state) of the structure under
        ``loads`` with the fixed DOFs at ``prescribed`` (the pairs' and platens' at zero):
        at the pairs, then summed over each platen."""
        u = self.solver.solve(loads, prescribed)
        m = self.model
        if not m.platens:
            return m.reactions(u, loads, dofs=self.P, tables=self._factorized_tables())
        r = m.reactions(u, loads, tables=self._factorized_tables())
        return np.concatenate([r[self.P], m.platen_forces(r)])

    def prescribe(self, prescribed: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``prescribed`` with the pair system's ``u`` written in (pairs and platens)."""
        out, n_p, n_pl = prescribed.copy(), len(self.P), len(self.model.platens)
        out[self.P] = self.to_global(u)
        return out + self.model.platen_field(u[n_p:n_p + n_pl]) if n_pl else out

    def to_global(self, u: np.ndarray) -> np.ndarray:  # the pair DOFs' (x, y) values
        return u[:len(self.P)]

    def _element_keys(self) -> list:  # what the solver's factorizations were made for
        return [self.model.element_key(e) for e in range(self.model.n_elements)]

    def _factorized_tables(self) -> tuple | None:
        """The state the solver factorized, for the model's products: None (the model's
        own, whose stiffness keys are cached) while the model is still in it."""
        return None if self._element_keys() == self._keys else self.tables

    def set_correction(self, force: np.ndarray | None) -> None:
        """Add the nodal force ``force`` (n_dofs,) to every load of the pair solves from now
        on (None: none). For a model whose material state has moved on from the one
        condensed: with ``force = (K_c - K) x`` of an iterate ``x``, a solve is one step of
        the initial-stiffness iteration ``K_c u = f + (K_c - K) x`` (plus the pair forces),
        whose fixed point is the model's own equilibrium."""
        self.correction = force
        if force is None:
            self.r_correction = 0.0
            return
        zero = self.model.loads(0.0).zero()
        self.r_correction = self._held_reactions(Loads(zero.element_f, force, 0.0),
                                                 np.zeros(self.model.n_dofs))

    def loads(self, factor: float) -> Loads:
        """The model's loads at ``factor``, with the correction force if one is set."""
        ld = self.model.loads(factor)
        return ld if self.correction is None else \
            Loads(ld.element_f, ld.point_f + self.correction, ld.delta_T)

    def update(self, elements) -> Update:
        """The named elements changed in the model: the solver refactorizes them, and the
        bonded groups holding them are condensed again (the other groups' columns of S stay,
        a unit displacement there does not reach the changed elements)."""
        done = self.solver.update(elements)
        self.tables = self.model.tables()
        self._keys = self._element_keys()
        self.set_correction(None)  # condensed at the model's state: nothing to correct
        groups = np.unique(self.element_group[list(elements)]) if len(elements) else []
        if len(groups):
            self._condense(groups)
            self._reduced_system()
        # the loads reach every group through the supports' reactions
        self._loads_at_pairs()
        return done

    def factorize(self, A):  # the reduced system's (a saddle point's: LU, pair_frames.py)
        return factorize_any(A)

    def r0(self, factor: float) -> np.ndarray:
        return self.r0_const + factor * (self.r0_full - self.r0_const) + self.r_correction

    def held_values(self, factor: float) -> np.ndarray:
        return self.held_const + factor * (self.held_full - self.held_const)

    def solve(self, state, offset_t, friction_force, r0, held,
              gain: np.ndarray | None = None, spring: float = 0.0) -> PairSolution | None:
        """Displacements and pair forces for the given states (stick/bonded: both directions
        tied; slip: normal tied, tangential force given; open: free); ``held``: the pair
        DOFs' values that supports or displacement control prescribe. None where a
        rigid-body motion is left free. ``gain`` (per pair): each slipping pair's tangential
        force is ``gain`` (mu times the force's sense on b) times its normal force of this
        solve, one non-symmetric system with the displacements (:meth:`_coupled_solve`).
        ``spring`` (N/m, with ``gain``) adds that tangential stiffness to every slipping
        pair from its slip reference ``offset_t``: a brick between two sliding joints takes
        the position of least spring energy (its force is in the pair's tangential force)."""
        n = self.n
        closed = state != OPEN
        tied_t = (state == STICK) | (state == BONDED)
        slip = state == SLIP
        F = np.zeros(n)
        np.add.at(F, self.bt[slip], friction_force[slip])
        np.add.at(F, self.at[slip], -friction_force[slip])
        root, off, forces = self._pattern(closed, tied_t, offset_t)
        S = self.S
        if gain is not None and slip.any():
            if spring > 0.0:  # S + k N N^T, r0 - k N ref over the slipping pairs
                p = np.flatnonzero(slip)
                N, _ = slip_coupling(self.pairs, self.at, self.bt, n, forces, closed, slip, gain)
                NN = spring * (N @ N.T)
                S = S + NN if self.sparse else S + NN.toarray()
                r0 = r0 - spring * (N @ offset_t[p])
            out = self._coupled_solve(root, off, r0, held, forces, closed, slip, gain, S)
            if out is None:
                return None
            u, f = out
            friction_force = np.zeros(len(state))
            # the tangential force on b: the slipping force and the spring's
            friction_force[slip] = f - spring * (u[self.bt[slip]] - u[self.at[slip]]
                                                 - offset_t[slip])
            F[:] = 0.0
            np.add.at(F, self.bt[slip], f)
            np.add.at(F, self.at[slip], -f)
        else:
            u = None if self.border is None else self.border.solve(root, off, F, r0, held)
            if u is not None:
                self.bordered_iterations += 1
            else:
                u = self._grouped_solve(root, off, F, r0, held)
                if u is None:
                    return None
        R = S @ u + r0 - F  # what the ties must supply
        lam = forces @ R
        # per pair, in (n, t): force on b, relative displacement of b from a
        n_closed = int(closed.sum())
        lam_n = np.zeros(len(state))
        lam_n[closed] = lam[:n_closed] * self.pairs.sign[closed]
        lam_t = friction_force * slip
        lam_t[tied_t] = lam[n_closed:]
        gap = self.pairs.sign * (u[self.bn] - u[self.an])
        slip_t = u[self.bt] - u[self.at]
        return PairSolution(u, lam_n, lam_t, gap, slip_t)

    def solve_linear(self, closed, tied_t, offset_t, S_add, r_add, r0, held,
                     control=None, slip=None, gain=None) -> tuple[PairSolution | None, int]:
        """The pairs with the given ties (``closed``: normal, ``tied_t``: tangent, at
        ``offset_t``) and a linear law on the others, ``S_add`` (sparse) and ``r_add`` added
        to ``S`` and ``r0``: a Newton iteration of the softening settle (:mod:`.joints`), by
        LU (a softening tangent is indefinite, non-symmetric with non-associated flow).
        Returns the solution (None where singular) and the sign of the reduced system's
        determinant (0 where singular): negative past a limit point of the structure.
        ``slip`` (closed pairs with a free tangent) and ``gain``: their tangential forces on
        b also ``gain`` times their normal forces, unknowns of the same system
        (:func:`~.pair_system.coupled_matrix`). ``control = (dr0, dheld, pick)``: the load
        factor an unknown too (:mod:`.opening`), ``r0`` and ``held`` changing by ``dr0``,
        ``dheld`` per unit factor; ``pick(u, du)`` gives the factor's change
        (``PairSolution.dfactor``) from the solution and its rate (two right-hand sides)."""
        root, off, forces = self._pattern(closed, tied_t, offset_t)
        S = self.S + S_add if self.sparse else self.S + S_add.toarray()
        r0 = r0 + r_add
        T, m, c0, free, G = self._free_groups(root, off, held)
        coupled = slip is not None and bool(slip.any())
        if coupled:
            N, DL = slip_coupling(self.pairs, self.at, self.bt, self.n, forces, closed, slip,
                                  gain)
            A = coupled_matrix(G, S, N, DL, self.sparse)
        else:
            N, DL = sp.csr_matrix((self.n, 0)), sp.csr_matrix((0, self.n))
            A = (G @ S @ G.T).tocsc() if self.sparse else np.asarray(G @ np.asarray(G @ S).T).T

        def right(v):  # the system's right-hand side for the net force v
            return np.concatenate([-(G @ v), DL @ v]) if coupled else -(G @ v)
        rhs, dfactor = right(S @ c0 + r0), 0.0
        if control is not None:  # the rate's right-hand side: the held values' rate lifted
            dr0, dheld, pick = control
            dc0 = np.zeros(m)
            dc0[T[self.held]] = dheld[self.held]  # a group's held DOFs share one value
            dc0 = dc0[T]
            rhs = np.column_stack([rhs, right(S @ dc0 + dr0)])
        try:
            x, sign = lu_solve_signed(A, rhs)
        except SingularMatrixError:
            return None, 0
        nf = len(free)
        if control is None:
            u, f = G.T @ x[:nf] + c0, x[nf:]
        else:  # the solution at this factor, moved along its rate by the factor's change
            u, f = G.T @ x[:nf, 0] + c0, x[nf:, 0]
            du = G.T @ x[:nf, 1] + dc0
            dfactor = pick(u, du)
            u, f, r0 = u + dfactor * du, f + dfactor * x[nf:, 1], r0 + dfactor * dr0
        if not np.isfinite(u).all():  # an LU of a nearly singular system
            return None, 0
        lam = forces @ (S @ u + r0 - N @ f)
        n_closed, lam_n, lam_t = int(closed.sum()), np.zeros(len(closed)), np.zeros(len(closed))
        lam_n[closed] = lam[:n_closed] * self.pairs.sign[closed]
        lam_t[tied_t] = lam[n_closed:]
        if coupled:
            lam_t[slip] = f
        return PairSolution(u, lam_n, lam_t, self.pairs.sign * (u[self.bn] - u[self.an]),
                            u[self.bt] - u[self.at], dfactor), sign

    def free_residual(self, closed, tied_t, offset_t, held, R: np.ndarray) -> np.ndarray:
        """``R`` summed over each free tie group: the softening settle's line-search residual."""
        root, off, _ = self._pattern(closed, tied_t, offset_t)
        T, m, known, _ = self._groups(root, off, held)
        return np.bincount(T, weights=R, minlength=m)[~known]

    def tie_forces(self, closed, tied_t, offset_t) -> sp.csr_matrix:
        """The ties' forces (normals, then tangents) from the net forces, as an operator."""
        return self._pattern(closed, tied_t, offset_t)[2]

    def _pattern(self, closed, tied_t, offset_t):
        """The ties of the given sets: each position's root and offset, and the operator
        giving the ties' forces from the net forces. The last pattern is kept: the settles'
        bisections solve one pattern many times."""
        key = (closed.tobytes(), tied_t.tobytes(), offset_t[tied_t].tobytes())
        if self._pattern_key == key:
            return self._pattern_value
        # ties u[j] = u[i] + o: the normal of every closed pair, then the tangent of the tied
        tie_i = np.concatenate([self.an[closed], self.at[tied_t]])
        tie_j = np.concatenate([self.bn[closed], self.bt[tied_t]])
        tie_o = np.concatenate([np.zeros(int(closed.sum())), offset_t[tied_t]])
        root, off = tie_groups(self.n, tie_i, tie_j, tie_o)
        # where a support or the displacement control holds both copies, it takes the force:
        # the tie carries none, so such a pair never opens or slips
        free_tie = np.flatnonzero(~(self.held[tie_i] & self.held[tie_j]))
        forces = tie_force_operator(self.n, tie_i[free_tie], tie_j[free_tie],
                                    rows=free_tie, m=len(tie_i))
        self._pattern_key = key
        self._pattern_value = (root, off, forces)
        return self._pattern_value

    def _groups(self, root, off, held):
        """The tie groups of a pattern: each position's group, their count, which are known
        (a group holding a supported or driven DOF has its value) and the known values."""
        _, T = np.unique(root, return_inverse=True)
        m = int(T.max()) + 1 if len(T) else 0
        known = np.zeros(m, dtype=bool)
        value = np.zeros(m)
        known[T[self.held]] = True
        value[T[self.held]] = held[self.held] - off[self.held]
        return T, m, known, value

    def _free_groups(self, root, off, held):
        """A pattern's groups ``T`` (``m`` of them), ``c0`` what the known groups and offsets
        give (the free groups at zero), the free groups and ``G`` summing each one's DOFs."""
        T, m, known, value = self._groups(root, off, held)
        free = np.flatnonzero(~known)
        G = sp.csr_matrix((np.ones(self.n), (T, np.arange(self.n))), shape=(m, self.n))
        return T, m, value[T] + off, free, G[free]

    def _grouped_solve(self, root, off, F, r0, held):
        """Assemble and factorize (again whenever the tie pattern changes) the system in the tie
        groups."""
        T, m, known, value = self._groups(root, off, held)
        So = self.S @ off
        solve_free, A_fk = self._reduced(T, m, known)
        rhs = np.bincount(T, weights=F - r0 - So, minlength=m)[~known] - A_fk @ value[known]
        v = value.copy()
        try:
            v[~known] = solve_free(rhs)
        except (np.linalg.LinAlgError, SingularMatrixError):
            return None
        return v[T] + off

    def _coupled_solve(self, root, off, r0, held, forces, closed, slip, gain, S):
        """The displacements and the slipping forces ``f = gain lam_n`` together: (u, f) of
        the slipping pairs, or None where the system is singular. With ``c0`` the
        displacements the known groups and the offsets give, the system of
        :func:`~.pair_system.coupled_matrix` and the right-hand side ``[-G (S c0 + r0),
        D L (S c0 + r0)]``, factorized anew for every pattern and set of gains (a Newton
        iteration's system). ``S``: the pairs' S, or S with the springs of :meth:`solve`."""
        _, _, c0, free, G = self._free_groups(root, off, held)
        N, DL = slip_coupling(self.pairs, self.at, self.bt, self.n, forces, closed, slip, gain)
        Sc = S @ c0 + r0
        rhs = np.concatenate([-(G @ Sc), DL @ Sc])
        try:
            x = factorize_lu(coupled_matrix(G, S, N, DL, self.sparse, symmetric=True))(rhs)
        except SingularMatrixError:
            return None
        if not np.isfinite(x).all():
            return None
        return G.T @ x[:len(free)] + c0, x[len(free):]

    def _reduced(self, T, m, known):
        """Factorized G S G^T on the free tie groups, G summing the positions of each group:
        of the tie pattern only (the friction bisection, changing forces only, reuses it)."""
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
            f = self.factorize(A_ff)
        except SingularMatrixError:
            f = _raise_singular
        self._reduced_key, self._reduced_value = key, (f, A_fk)
        return f, A_fk


def _raise_singular(b):
    raise SingularMatrixError("the reduced pair system is singular")
