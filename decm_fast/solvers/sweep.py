"""The frame of the paper's sweeps (Section 3.1), the condensed operator of one element
under them, and the records a stabilisation keeps.

The sweeps see the grid with the primary support at the bottom (:class:`SweepLayout`,
:func:`primary_support_edge`). Each element, in its fixed pattern of Dirichlet and Neumann
twin DOFs, is solved by one dense product (:class:`SweepOperator`), shared by the elements of
one type (:mod:`.element_types`). :class:`StabilisationHistory` records the cycles.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .history import History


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
    """The edge the sweep treats as the paper's clamped bottom: the most constrained one
    (supports and displacement control both hold it)."""
    best, score = "bottom", -1
    for edge in ("bottom", "left", "right", "top"):
        s = sum(len(sup.fix) for sup in scene.supports if sup.edge == edge)
        s += sum(len(ld.components) for ld in scene.loads
                 if ld.kind == "displacement" and ld.edge == edge)
        if s > score:
            best, score = edge, s
    return best


@dataclass
class RowStabilisation:
    """One stabilisation of a view row: its left-to-right-to-left cycles until the row's
    twin-node gap fell below the inner tolerance."""

    cycle: int  # the outer cycle it belongs to
    direction: str  # "down" (top-to-bottom pass) or "up"
    row: int  # view row
    inner: int = 0  # inner cycles done
    gap: float = 0.0  # the last relative gap
    gaps: list = field(default_factory=list)  # relative gap after each inner cycle


@dataclass
class TwinData:
    """The twin-node data of one kind of interface at the end of a stabilisation, per
    interface DOF: the force imposed on the Neumann twin, the summed reaction of the
    Dirichlet twins, and the displacement gap between them."""

    dof: np.ndarray
    force: np.ndarray
    reaction: np.ndarray
    gap: np.ndarray


@dataclass
class StabilisationHistory(History):
    """What the stabilisation did: the relative twin-node gap after every outer cycle
    (``gaps``), the force mismatch of the downward passes, every row stabilisation, and the
    element solves. ``sweep_edge`` is the support the sweep treats as the paper's bottom;
    ``twins`` the twin-node data at the end (:meth:`Stabilisation.twins`)."""

    inner_tol: float = 0.0
    force_gaps: list = field(default_factory=list)
    rows: list = field(default_factory=list)  # RowStabilisation, in order
    element_solves: int = 0
    sweep_edge: str = "bottom"
    twins: dict = field(default_factory=dict)

    measure = "relative twin-node gap"

    @property
    def final_gap(self) -> float:
        """Largest gap left: the last outer gap and each row's last inner gap."""
        last_inner = {r.row: r.gap for r in self.rows}
        return float(max([*self.gaps[-1:], *last_inner.values()], default=0.0))

    @property
    def inner_counts(self) -> list:
        """Inner cycle counts of each row stabilisation, grouped by outer cycle."""
        out: dict = {}
        for r in self.rows:
            out.setdefault(r.cycle, []).append(r.inner)
        return [out[k] for k in sorted(out)]

    def as_dict(self) -> dict:
        return {**super().as_dict(), "inner_tol": self.inner_tol,
                "force_gaps": self.force_gaps, "inner_counts": self.inner_counts,
                "element_solves": self.element_solves, "sweep_support_edge": self.sweep_edge}

    def report(self) -> list:
        inner = self.inner_counts
        return [("outer cycles", str(self.iterations)),
                ("inner cycles", f"first {inner[0]}, last {inner[-1]}" if inner else "-"),
                ("element solves", f"{self.element_solves:,}"),
                ("final gap", f"{self.final_gap:.2e} (tol {self.tol:g})")]

    def failure_report(self) -> list:
        lines = super().failure_report()
        if self.rows:
            lines.append("  last row stabilisation gaps: "
                         + ", ".join(f"{g:.2e}" for g in self.rows[-1].gaps[-8:]))
        return lines


class SweepOperator:
    """Condensed operator of all elements with one stiffness and one Dirichlet/Neumann
    pattern of the sweeps.

    Local DOFs: ``free`` (solved), among them the Neumann twin DOFs ``N`` (positions in
    ``free``), and the Dirichlet twin DOFs ``D``; supported DOFs are zero. One element solve
    is ``[u_N; r_D] = c + M [g_N; u_D]``.
    """

    def __init__(self, Kl, free, N_pos, D, factor):
        self.free, self.N_pos, self.D = free, N_pos, D
        self.K_fD = Kl[free][:, D].tocsr()
        self.K_Df = self.K_fD.T.tocsr()
        K_DD = Kl[D][:, D].toarray()
        self.factor = factor
        nN, nD, nf = len(N_pos), len(D), len(free)
        E_N = np.zeros((nf, nN))
        E_N[N_pos, np.arange(nN)] = 1.0
        X = self.factor(np.hstack([E_N, self.K_fD.toarray()])) if nN + nD else np.zeros((nf, 0))
        XN = X[N_pos]
        M = np.empty((nN + nD, nN + nD))
        M[:nN, :nN] = XN[:, :nN]
        M[:nN, nN:] = -XN[:, nN:]
        M[nN:, :nN] = self.K_Df @ X[:, :nN]
        M[nN:, nN:] = K_DD - self.K_Df @ X[:, nN:]
        self.M = np.ascontiguousarray(M)
        self.nN, self.nD = nN, nD
