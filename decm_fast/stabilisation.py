"""The paper's stabilisation cycles (Section 3.1), on separate element workspaces.

Every discrete element keeps its own stiffness and is factorized once. The twin nodes on
its sides carry either imposed displacements (Dirichlet) or imposed forces (Neumann), in a
pattern fixed for the whole run (the cross-point recipe of ``notes/numerics.md``), written
in the frame of the sweep ("view"): the support is at the bottom.

- view-bottom side: Dirichlet, displacement ``lam_h`` (semi-sums, row level);
- view-right side: Dirichlet, displacement ``lam_v`` (semi-sums, element level);
- view-left side: Neumann, force ``g_v`` (semi-differences, element level);
- view-top side: Neumann, force ``g_h`` (semi-differences, row level);
- supports win over everything, then bottom over right; so an interior cross point is
  Neumann only in the lower-right of its four elements, which receives the force of the
  element on its left and the sum of the reactions of the two elements above.

Every global DOF that is not supported is therefore free in exactly one element, its owner,
which also takes its point loads. Interface data is kept per global DOF.

Inner cycles run left-to-right-to-left over the elements of a row, outer cycles
top-to-bottom-to-top over the rows; both are while-loops on the relative twin-node gap.
The scheme contracts by 0.5 per cycle when it converges, and diverges when stiff material
reaches the element sides; divergence is detected and raised with the history.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .assembly import Model, _dofs
from .errors import ConvergenceError, SweepPatternError
from .factor import SingularMatrixError, factorize

log = logging.getLogger(__name__)

# Divergence: over a window of cycles the relative gap has not fallen (by 10%) while the
# absolute gap has grown tenfold. The absolute gap alone is not enough: while the load
# spreads through a tall grid it grows legitimately, together with the displacements. The
# relative gap alone is not enough either: when the scheme diverges the displacements grow
# with the gap and their ratio settles near 1.
_WINDOWS = (6, 40)
_STAGNATION = 100  # cycles without a new best relative gap


class SweepLayout:
    """The paper's sweep frame on the grid: view rows run parallel to the primary support.

    ``element(i, j)`` gives the (row, col) of view element (i, j); view row ``n_rows - 1``
    touches the primary support. ``down``, ``up``, ``next``, ``prev`` name the actual sides
    playing the paper's bottom, top, right and left.
    """

    def __init__(self, rows: int, cols: int, edge: str):
        self.edge = edge
        if edge in ("bottom", "top"):
            self.n_rows, self.n_cols = rows, cols
            self.down, self.up = ("bottom", "top") if edge == "bottom" else ("top", "bottom")
            self.next, self.prev = "right", "left"
        else:
            self.n_rows, self.n_cols = cols, rows
            self.down, self.up = ("left", "right") if edge == "left" else ("right", "left")
            self.next, self.prev = "bottom", "top"
        self._rows, self._cols = rows, cols

    def element(self, i: int, j: int) -> tuple[int, int]:
        R, C = self._rows, self._cols
        return {"bottom": (i, j), "top": (R - 1 - i, j), "left": (j, C - 1 - i),
                "right": (j, i)}[self.edge]


def primary_support_edge(scene) -> str:
    """The edge the sweep treats as the paper's clamped bottom: the most constrained one."""
    best, score = "bottom", -1
    for edge in ("bottom", "left", "right", "top"):
        s = sum(len(sup.fix) for sup in scene.supports if sup.edge == edge)
        if s > score:
            best, score = edge, s
    return best


@dataclass
class _Workspace:
    """One element's fixed Dirichlet/Neumann pattern, operators and current solution."""

    e: int
    row: int
    col: int
    gdof: np.ndarray  # local -> global DOF
    free: np.ndarray  # local free DOFs
    dir: np.ndarray  # local Dirichlet DOFs (support, then lam_h, then lam_v entries mixed)
    factor: object
    K_fD: object
    K_Df: object
    K_DD: object
    f_free: np.ndarray
    f_dir: np.ndarray
    d_sup: np.ndarray  # positions in dir that are supported (value 0)
    d_h: np.ndarray  # positions in dir taking lam_h
    d_v: np.ndarray  # positions in dir taking lam_v
    g_d_h: np.ndarray  # their global DOFs
    g_d_v: np.ndarray
    n_v: np.ndarray  # positions in free receiving g_v (view-left interface)
    n_h: np.ndarray  # positions in free receiving g_h (view-top interface)
    g_n_v: np.ndarray
    g_n_h: np.ndarray
    u_free: np.ndarray = None
    u_dir: np.ndarray = None
    reaction: np.ndarray = None  # on the Dirichlet DOFs, from the latest solve


@dataclass
class History:
    """What the stabilisation did: the gap after every cycle, at both levels."""

    tol: float
    inner_tol: float
    gaps: list = field(default_factory=list)  # relative row-level gap after each outer cycle
    force_gaps: list = field(default_factory=list)  # relative force mismatch, downward pass
    rows: list = field(default_factory=list)  # one dict per row stabilisation
    element_solves: int = 0

    @property
    def iterations(self) -> int:
        return len(self.gaps)

    @property
    def final_gap(self) -> float:
        """Largest gap left: the last outer gap and each row's last inner gap."""
        last_inner = {r["row"]: r["gap"] for r in self.rows}
        return float(max([*self.gaps[-1:], *last_inner.values()], default=0.0))

    @property
    def inner_counts(self) -> list:
        """Inner cycle counts of each row stabilisation, grouped by outer cycle."""
        out: dict = {}
        for r in self.rows:
            out.setdefault(r["cycle"], []).append(r["inner"])
        return [out[k] for k in sorted(out)]

    def as_dict(self) -> dict:
        return {"method": "decm", "tol": self.tol, "inner_tol": self.inner_tol,
                "gaps": self.gaps, "force_gaps": self.force_gaps,
                "inner_counts": self.inner_counts, "rows": self.rows,
                "element_solves": self.element_solves}


class Stabilisation:
    """The DECM solve of a :class:`~decm_fast.assembly.Model` by the paper's cycles."""

    def __init__(self, model: Model, layout: SweepLayout):
        self.model = model
        self.layout = layout
        n = model.n_dofs
        self.lam_h = np.zeros(n)
        self.lam_v = np.zeros(n)
        self.g_h = np.zeros(n)
        self.g_v = np.zeros(n)
        self._factors: dict = {}
        t0 = time.perf_counter()
        self.ws = [[self._workspace(i, j) for j in range(layout.n_cols)]
                   for i in range(layout.n_rows)]
        self._check_ownership()
        self.t_factor = time.perf_counter() - t0

    # ---------------------------------------------------------------- set-up
    def _workspace(self, i: int, j: int) -> _Workspace:
        model, lay = self.model, self.layout
        gm = model.mesh
        row, col = lay.element(i, j)
        e = gm.element_index(row, col)
        m = gm.elements[e]
        gdof = _dofs(gm.local_to_global[e])
        nl = len(gdof)
        sup = model.fixed[gdof]
        is_h = np.zeros(nl, dtype=bool)
        is_v = np.zeros(nl, dtype=bool)
        if i < lay.n_rows - 1:  # an interface below: Dirichlet (bottom wins over right)
            is_h[_dofs(m.sides[lay.down])] = True
            is_h &= ~sup
        if j < lay.n_cols - 1:  # an interface on the right: Dirichlet
            is_v[_dofs(m.sides[lay.next])] = True
            is_v &= ~(sup | is_h)
        is_dir = sup | is_h | is_v
        self._check_restrained(row, col, gm.points[gm.local_to_global[e]], is_dir)
        free = np.flatnonzero(~is_dir)
        dirs = np.flatnonzero(is_dir)
        pos_free = np.full(nl, -1)
        pos_free[free] = np.arange(len(free))
        pos_dir = np.full(nl, -1)
        pos_dir[dirs] = np.arange(len(dirs))
        on_prev = np.zeros(nl, dtype=bool)
        on_up = np.zeros(nl, dtype=bool)
        if j > 0:
            on_prev[_dofs(m.sides[lay.prev])] = True
        if i > 0:
            on_up[_dofs(m.sides[lay.up])] = True
        n_v = np.flatnonzero(on_prev & ~is_dir)
        n_h = np.flatnonzero(on_up & ~is_dir)
        Kl = model.element_K[e]
        key = (m.key, free.tobytes())
        if key not in self._factors:
            try:
                self._factors[key] = factorize(Kl[free][:, free])
            except SingularMatrixError as err:
                raise SweepPatternError(f"element [{row}, {col}]: its free stiffness is singular "
                                        f"under the sweep pattern ({err})") from None
        # point loads go to the owner of each DOF only: the element where it is free
        f = model.element_f[e].copy()
        f[free] += model.point_f[gdof[free]]
        return _Workspace(
            e=e, row=row, col=col, gdof=gdof, free=free, dir=dirs, factor=self._factors[key],
            K_fD=Kl[free][:, dirs].tocsr(), K_Df=Kl[dirs][:, free].tocsr(),
            K_DD=Kl[dirs][:, dirs].tocsr(), f_free=f[free], f_dir=f[dirs],
            d_sup=pos_dir[np.flatnonzero(sup)], d_h=pos_dir[np.flatnonzero(is_h)],
            d_v=pos_dir[np.flatnonzero(is_v)], g_d_h=gdof[is_h], g_d_v=gdof[is_v],
            n_v=pos_free[n_v], n_h=pos_free[n_h], g_n_v=gdof[n_v], g_n_h=gdof[n_h],
            u_free=np.zeros(len(free)), u_dir=np.zeros(len(dirs)), reaction=np.zeros(len(dirs)))

    @property
    def n_factorizations(self) -> int:
        return len(self._factors)

    def _check_restrained(self, row, col, xy, is_dir):
        # the three rigid-body modes restricted to the Dirichlet DOFs must have rank 3
        nodes = np.repeat(np.arange(len(xy)), 2)
        comp = np.tile([0, 1], len(xy))
        sel = is_dir
        x, y = xy[nodes[sel], 0], xy[nodes[sel], 1]
        c = comp[sel]
        modes = np.column_stack([(c == 0) * 1.0, (c == 1) * 1.0,
                                 np.where(c == 0, -(y - xy[:, 1].mean()), x - xy[:, 0].mean())])
        rank = 0 if len(modes) == 0 else np.linalg.matrix_rank(modes, tol=1e-9 * max(
            1.0, float(np.abs(modes).max())))
        if rank < 3:
            raise SweepPatternError(
                f"element [{row}, {col}] would be unrestrained under the sweep pattern for the "
                f"support on the {self.layout.edge} edge: its Dirichlet DOFs (supports, and the "
                f"interfaces on its {self.layout.down} and {self.layout.next} sides) leave "
                f"{3 - rank} of its 3 rigid-body modes free. Support a whole edge, or use "
                "method='monolithic'.")

    def _check_ownership(self):
        # every unsupported DOF must be free in exactly one element
        count = np.zeros(self.model.n_dofs, dtype=np.int64)
        for row in self.ws:
            for w in row:
                np.add.at(count, w.gdof[w.free], 1)
        bad = (count != 1) & ~self.model.fixed
        if bad.any():  # pragma: no cover - guaranteed by the pattern
            raise RuntimeError(f"{int(bad.sum())} DOFs are not owned by exactly one element")

    # ---------------------------------------------------------------- one element
    def solve_element(self, w: _Workspace) -> None:
        """Solve one workspace with the current twin-node data; keep its reactions."""
        uD = w.u_dir
        uD[w.d_sup] = 0.0
        uD[w.d_h] = self.lam_h[w.g_d_h]
        uD[w.d_v] = self.lam_v[w.g_d_v]
        rhs = w.f_free - w.K_fD @ uD
        rhs[w.n_v] += self.g_v[w.g_n_v]
        rhs[w.n_h] += self.g_h[w.g_n_h]
        w.u_free = w.factor(rhs)
        w.reaction = w.K_Df @ w.u_free + w.K_DD @ uD - w.f_dir
        self.history.element_solves += 1

    def _scale(self) -> float:
        return max(max(float(np.abs(w.u_free).max(initial=0.0)),
                       float(np.abs(w.u_dir).max(initial=0.0))) for r in self.ws for w in r)

    # ---------------------------------------------------------------- one row
    def stabilise_row(self, i: int, cycle: int, direction: str) -> None:
        """Left-to-right-to-left cycles over view row ``i`` until its twin-node gap < tol."""
        row = self.ws[i]
        nJ = len(row)
        record = {"cycle": cycle, "pass": direction, "row": i, "inner": 0, "gap": 0.0, "gaps": []}
        self.history.rows.append(record)
        if nJ == 1:
            self.solve_element(row[0])
            record["inner"] = 1
            return
        abs_gaps, rel_gaps = [], []
        for k in range(1, self.max_cycles + 1):
            # left to right: impose forces on the left, compute reactions on the right
            for j in range(nJ):
                w = row[j]
                self.solve_element(w)
                if j < nJ - 1:
                    # semi-difference: the reaction acts with opposite sign on the neighbour
                    self.g_v[w.g_d_v] = 0.5 * (self.g_v[w.g_d_v] - w.reaction[w.d_v])
            # right to left: impose displacements on the right, compute those on the left
            gap = 0.0
            for j in range(nJ - 1, 0, -1):
                w = row[j]
                if j < nJ - 1:
                    self.solve_element(w)
                u_left = w.u_free[w.n_v]
                lam = self.lam_v[w.g_n_v]
                gap = max(gap, float(np.abs(u_left - lam).max(initial=0.0)))
                self.lam_v[w.g_n_v] = 0.5 * (lam + u_left)  # semi-sum
            scale = self._scale()
            rel = gap / scale if scale > 0 else 0.0
            record["inner"] = k
            record["gap"] = rel
            record["gaps"].append(rel)
            abs_gaps.append(gap)
            rel_gaps.append(rel)
            self._guard(rel_gaps, abs_gaps, f"row stabilisation (view row {i}, outer cycle "
                        f"{cycle})")
            if rel < self.inner_tol:
                return
        raise ConvergenceError(
            f"the row stabilisation of view row {i} did not reach tol = {self.inner_tol:g} in "
            f"{self.max_cycles} cycles (gap {record['gap']:.3g})", self.history, "max_cycles")

    def _guard(self, rel_gaps, abs_gaps, where):
        """Raise ConvergenceError on a non-finite, diverging or stagnating gap."""
        if not (math.isfinite(abs_gaps[-1]) and math.isfinite(rel_gaps[-1])):
            raise ConvergenceError(f"{where}: the twin-node gap became non-finite",
                                   self.history, "non-finite")
        for w in _WINDOWS:
            if len(rel_gaps) > w and rel_gaps[-1] >= 0.9 * rel_gaps[-1 - w] \
                    and abs_gaps[-1] > 10.0 * abs_gaps[-1 - w]:
                raise ConvergenceError(
                    f"{where}: the stabilisation diverges (over {w} cycles the absolute gap "
                    f"grew from {abs_gaps[-1 - w]:.3g} to {abs_gaps[-1]:.3g} m while the "
                    f"relative gap stayed at {rel_gaps[-1]:.3g}). The paper's scheme is known "
                    "to diverge when stiff material reaches the element sides and on slender "
                    "elements; use method='monolithic'.", self.history, "diverged")
        n = _STAGNATION
        if len(rel_gaps) > n and min(rel_gaps[-n:]) >= min(rel_gaps[:-n]):
            raise ConvergenceError(
                f"{where}: the gap has not improved for {n} cycles (best "
                f"{min(rel_gaps):.3g}, tol {self.tol:g})", self.history, "stagnated")

    # ---------------------------------------------------------------- the outer cycles
    def run(self, tol: float, inner_tol: float, max_cycles: int, progress=None) -> History:
        """Outer cycles until the row-level gap is below ``tol``; rows to ``inner_tol``."""
        nI = self.layout.n_rows
        # with a single row the element-level loop is the whole stabilisation
        inner_tol = tol if nI == 1 else inner_tol
        self.tol, self.inner_tol, self.max_cycles = tol, inner_tol, max_cycles
        self.history = History(tol=tol, inner_tol=inner_tol)
        dirty = [True] * nI
        abs_gaps = []
        for cycle in range(1, max_cycles + 1):
            # top to bottom: impose forces on the upper sides, compute them on the lower sides
            fgap, fscale = 0.0, 0.0
            for i in range(nI):
                if dirty[i]:
                    self.stabilise_row(i, cycle, "down")
                    dirty[i] = False
                if i < nI - 1:
                    R = np.zeros(self.model.n_dofs)
                    for w in self.ws[i]:
                        np.add.at(R, w.g_d_h, w.reaction[w.d_h])
                    gd = np.unique(np.concatenate([w.g_d_h for w in self.ws[i]]))
                    fgap = max(fgap, float(np.abs(self.g_h[gd] + R[gd]).max(initial=0.0)))
                    fscale = max(fscale, float(np.abs(R[gd]).max(initial=0.0)))
                    self.g_h[gd] = 0.5 * (self.g_h[gd] - R[gd])  # semi-difference
                    dirty[i + 1] = True
            # bottom to top: impose displacements on the lower sides, compute the upper ones
            gap = 0.0
            for i in range(nI - 1, -1, -1):
                if dirty[i]:
                    self.stabilise_row(i, cycle, "up")
                    dirty[i] = False
                if i > 0:
                    gd = np.concatenate([w.g_n_h for w in self.ws[i]])
                    u_top = np.concatenate([w.u_free[w.n_h] for w in self.ws[i]])
                    lam = self.lam_h[gd]
                    gap = max(gap, float(np.abs(u_top - lam).max(initial=0.0)))
                    self.lam_h[gd] = 0.5 * (lam + u_top)  # semi-sum
                    dirty[i - 1] = True
            scale = self._scale()
            rel = gap / scale if scale > 0 else 0.0
            self.history.gaps.append(rel)
            self.history.force_gaps.append(fgap / fscale if fscale > 0 else 0.0)
            abs_gaps.append(gap)
            if progress is not None:
                progress(cycle, rel)
            log.debug("outer cycle %d: gap %.3e", cycle, rel)
            if nI == 1 or rel < tol:
                break
            self._guard(self.history.gaps, abs_gaps, f"outer cycle {cycle}")
        else:
            raise ConvergenceError(
                f"the stabilisation did not reach tol = {tol:g} in {max_cycles} outer cycles "
                f"(gap {self.history.gaps[-1]:.3g})", self.history, "max_cycles")
        return self.history

    # ---------------------------------------------------------------- results
    def displacement(self) -> np.ndarray:
        """Global displacements (2N,): each DOF from its owner element, supports zero."""
        u = np.zeros(self.model.n_dofs)
        for row in self.ws:
            for w in row:
                u[w.gdof[w.free]] = w.u_free
        return u

    def twins(self) -> dict:
        """Twin-node data per interface DOF: imposed force, summed reaction, displacement gap."""
        out = {}
        n = self.model.n_dofs
        for name, g, lam, d_attr, gd_attr, n_attr, gn_attr in (
                ("vertical", self.g_v, self.lam_v, "d_v", "g_d_v", "n_v", "g_n_v"),
                ("horizontal", self.g_h, self.lam_h, "d_h", "g_d_h", "n_h", "g_n_h")):
            R = np.zeros(n)
            used = np.zeros(n, dtype=bool)
            u_n = np.zeros(n)
            for row in self.ws:
                for w in row:
                    np.add.at(R, getattr(w, gd_attr), w.reaction[getattr(w, d_attr)])
                    used[getattr(w, gd_attr)] = True
                    u_n[getattr(w, gn_attr)] = w.u_free[getattr(w, n_attr)]
            dof = np.flatnonzero(used)
            out[name] = {"dof": dof, "force": g[dof].copy(), "reaction": R[dof],
                         "gap": u_n[dof] - lam[dof]}
        return out


def solve_decm(model: Model, tol: float, inner_tol: float, max_cycles: int,
               progress=None) -> tuple[np.ndarray, dict]:
    """Run the paper's stabilisation on ``model``; return displacements and run information."""
    edge = primary_support_edge(model.scene)
    layout = SweepLayout(model.mesh.rows, model.mesh.cols, edge)
    stab = Stabilisation(model, layout)
    t0 = time.perf_counter()
    history = stab.run(tol, inner_tol, max_cycles, progress)
    t1 = time.perf_counter()
    u = stab.displacement()
    if not np.isfinite(u).all():  # pragma: no cover - guarded per cycle
        raise ConvergenceError("non-finite displacements", history, "non-finite")
    log.info("decm: %d outer cycles, %d element solves, %d factorizations, gap %.2e",
             len(history.gaps), history.element_solves, stab.n_factorizations,
             history.gaps[-1] if history.gaps else 0.0)
    return u, {"history": history, "twins": stab.twins(), "sweep_edge": edge,
               "factorizations": stab.n_factorizations,
               "timings": {"factor": stab.t_factor, "solve": t1 - t0}}
