"""Crack propagation in load steps: the loop of the paper's Fig. 32.

1. Impose load step k (displacement control: the driven edges' displacements; load control
   works the same way with the loads).
2. Solve.
3. Compute d at every crack tip (:mod:`decm_fast.fracture.tips`), then the nucleation scan
   over every triangle of every crackable material, away from the tips.
4. While the smallest d < 0: grow that tip by one increment (or start a crack where the
   scan found it), remesh the elements the change crosses, hand them to the solver and
   solve again. One change at a time, as the paper aligns one pair at a time.
5. Go to the next step.

In load control the run ends at the first onset: the peak, whose load factor is found
between the last two steps (:class:`Onset`). ``max_increments`` bounds the changes per
step; reaching it raises
:class:`~decm_fast.errors.ConvergenceError` with the history of the increments. Only the
elements a change crosses are meshed again (:func:`~decm_fast.mesh.build_mesh` keeps the
others' meshes), and the solver keeps every other element's factorization
(:meth:`~decm_fast.solvers.Solver.remesh`).

Crack faces are traction-free while they open. Once faces would overlap, every solve goes
through the crack face pairs, with the Section 2.1 laws: closed faces stick or slip by
Coulomb (``crack_friction``), open ones carry nothing (:mod:`decm_fast.contact.crack_faces`).
A piece the cracks cut out that no support holds is solved through the pairs too: closed
crack faces may hold it (a wedge in compression, sliding with friction); if they open, or
no face touches it, it is reported as a mechanism, by name.

Bonded inclusion contours (:mod:`decm_fast.fracture.contours`) take part in both checks:
the scan judges every contour segment by its bond, and a tip that lands on a contour runs
along it while the bond is the more critical (detachment). A tip branches where both of
its ways are critical together: both tangency planes of the pole rule in the material, or
both ways along a contour it has just reached. A tip that meets another crack stops on it.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from .. import kernels as K
from ..contact import (
    OPEN,
    SETTLES,
    STICK,
    ContactHistory,
    ContactStep,
    PairStates,
    step_record,
)
from ..contact.crack_faces import CrackFaceProblem, crack_pairs
from ..errors import (
    ConvergenceError,
    Failure,
    MeshError,
    SingularMatrixError,
    UnsupportedError,
)
from ..fracture import NEVER_CRACKS, leon_a, scan
from ..fracture.contours import (
    BondSites,
    bond_sites,
    bond_tractions,
    contour_paths,
    first_crossing,
)
from ..fracture.cracks import Branch, CrackSet, crack_ends, seed_crack
from ..fracture.tips import TIE, TipCheck, check_tip, locate, near_triangles, wrap_angle
from ..mesh import build_mesh
from ..mesh.cracks import CrackFaces, free_surface_edges, split_crack_nodes, triangle_pieces
from ..model import Model
from ..scene import Scene, SceneError, SolverOptions
from ..solvers import BACKEND, SOLVERS, make_solver
from ..solvers.secant import ANDERSON_DEPTH, Anderson, SecantIteration
from .checkpoint import Checkpoint, Saved
from .equilibrium import verified
from .records import LoadStep, Run

log = logging.getLogger(__name__)

COMPENETRATION = 1e-6  # crack-face overlap, relative to the largest displacement, let pass
# the secant iterations around a crack contact solve keep the pairs' condensation this many
# iterations at most; from then on they condense the pairs at every state (the contact
# states may flip between initial-stiffness steps where the moduli have fallen far from
# those condensed, and the iterations never settle)
CONDENSE_EVERY = 25


class LoosePiece(ConvergenceError):
    """The cracks cut out a piece that neither a support nor its crack faces hold;
    ``nodes``: the copies of the crack face pair whose change let it go, where the contact
    solve said (the piece is one of theirs)."""

    def __init__(self, message: str, history, reason: str, nodes: tuple = ()):
        super().__init__(message, history, reason)
        self.nodes = nodes


class FreePiece(NamedTuple):
    """A piece the cracks cut out that no support holds: where it lies (its extent and
    elements, in words), its nodes, triangles and elements."""

    where: str
    nodes: np.ndarray
    triangles: np.ndarray
    elements: tuple


class Nucleus(NamedTuple):
    """Where a crack would start: its d (Pa), the point, the crack line's direction (rad),
    and, for one on a bonded contour, that contour (-1: in a material) and the arc
    parameter of the point on it."""

    d: float
    point: np.ndarray
    direction: float
    contour: int = -1
    arc: float = 0.0


@dataclass(frozen=True)
class Increment:
    """One change of the crack pattern: the load step, the crack and branch (-1: a
    nucleation), d before the change (Pa), the direction taken (rad), the kink from the
    tip's heading (rad), the elements meshed again, what the solver refactorized for them,
    and the seconds it took: meshing (and the new model), the solver's update, the solve
    after it and the criterion on the new field."""

    step: int
    crack: int
    branch: int
    d: float
    direction: float
    kink: float
    elements: tuple
    factorizations: int
    mesh_seconds: float
    update_seconds: float
    solve_seconds: float = 0.0
    check_seconds: float = 0.0

    @property
    def seconds(self) -> float:
        """The whole increment: mesh, update, solve and criterion."""
        return self.mesh_seconds + self.update_seconds + self.solve_seconds + \
            self.check_seconds


@dataclass(frozen=True)
class CrackStep:
    """The cracks at the end of a load step: increments made in it, growing tips, the
    smallest d left (Pa; inf without tips or crackable material), the elements updated."""

    increments: int
    tips: int
    smallest_d: float
    elements: tuple


@dataclass
class CrackHistory:
    """Every increment and every step of a cracking run (what an error carries)."""

    method: str
    increments: list = field(default_factory=list)
    steps: list = field(default_factory=list)

    def report(self) -> str:
        return "\n".join(f"step {i.step}: crack {i.crack} branch {i.branch}, d = {i.d:.4g} Pa, "
                         f"kink {math.degrees(i.kink):.2f} deg, elements {list(i.elements)}"
                         for i in self.increments)

    def failure_report(self) -> list:
        """The last increments, as the CLI shows a failed run (the history protocol)."""
        lines = self.report().splitlines()[-6:]
        return ["  last increments:"] + [f"    {line}" for line in lines] if lines else []


@dataclass(frozen=True)
class Onset:
    """Where the crack pattern began to change in a load step: the load factor at which the
    smallest d reached 0 (between the previous step and this one, on the mesh then), the
    displacements there and that model, and the first change: ``"tip"`` (an existing tip
    grows) or ``"nucleation"``, at ``point``; ``tables`` the model's material state then
    (an effective law's secant state moves on after the onset)."""

    step: int
    factor: float
    u: np.ndarray
    model: Model
    kind: str = "tip"
    point: np.ndarray | None = None
    tables: tuple | None = None


@dataclass
class CrackState:
    """What the next load step of a cracking run starts from, as a checkpoint keeps it: the
    cracks, their history and onsets, the field of the last step (load factor, stresses,
    displacements), the crack face pairs' positions and states at the last contact solve,
    and the pieces no support holds (with the surfaces they were found for). The meshes,
    the model and the solvers are rebuilt from the cracks: meshing is content-addressed,
    so the rebuilt ones are those the run had."""

    cracks: CrackSet
    history: CrackHistory
    onsets: list
    before: tuple
    pair_states: tuple | None
    contact_history: ContactHistory
    free: list
    surfaces: tuple | None
    times: dict
    removed: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    removals: list = field(default_factory=list)
    # the largest force a secant solve judged its residual by (the floor of the next one's)
    secant_force: float = 0.0


@dataclass
class CrackRun:
    """The cracks of a run: the crack records, the tip radius r, the increment length, the
    direction rule, every increment, the crack faces of the last mesh, the onset of every
    step that changed the cracks, (load control) the peak where the run ended, and the
    pieces that came off (``loose_pieces = "remove"``), by load step."""

    cracks: list
    radius: float
    increment: float
    rule: str
    history: CrackHistory
    faces: CrackFaces | None = None
    onsets: list = field(default_factory=list)
    peak: Onset | None = None  # load control: where the cracks started, and the run ended
    removals: list = field(default_factory=list)  # (load step, the pieces that came off)


def tip_checks(scene: Scene, factor: float = 1.0, method: str | None = None) -> list:
    """The criterion at every tip of the scene's initial cracks under its loads at
    ``factor``, nothing grown: one ``(crack, branch, TipCheck)`` per tip."""
    scene = scene.with_solver(method=method)
    analysis = CrackingAnalysis(scene, scene.solver)
    _, model, _, _ = analysis._build()
    solver = make_solver(model, scene.solver)
    loads = model.loads(factor)
    u = solver.solve(loads, model.prescribed(factor))
    stress = analysis._stress(model, u, loads)
    return [(ci, bi, chk) for ci, bi, _, chk in analysis._checks(model, stress)]


class CrackingAnalysis:
    """The load steps of a scene with ``[fracture]`` or ``[[cracks]]``."""

    def __init__(self, scene: Scene, options: SolverOptions, comm=None, progress=None,
                 checkpoint: Checkpoint | None = None, resume: Saved | None = None):
        """``checkpoint`` keeps the state after every load step (:class:`CrackState`);
        ``resume`` (a state it saved) continues after the last step saved."""
        if scene.relaxed_sides():
            raise SceneError("interfaces", [i.kind for i in scene.interfaces],
                             "cracks together with contact or cohesive interfaces are not "
                             "supported yet")
        self.scene = scene
        self.options = options
        self.comm = comm
        self.progress = progress
        self.checkpoint = checkpoint
        self.resume = resume
        self.secant_iterations = 0  # of the effective laws, summed over every solve
        fr = scene.fracture
        self.f_t = np.array([m.f_t if m.crackable and fr is not None else NEVER_CRACKS
                             for m in scene.material_table])
        self.a = np.array([leon_a(m.f_t, m.f_c) if m.crackable else math.nan
                           for m in scene.material_table])
        crackable = [m for m in scene.material_table if m.crackable]
        if fr is not None and crackable:
            self.radius = min(fr.radius(m) for m in crackable)
            self.increment = fr.step(self.radius)
        elif fr is not None:  # only inclusion bonds crack: the scene gives r
            self.radius = fr.tip_radius
            self.increment = fr.step(self.radius)
        else:  # initial cracks only: the faces are meshed, nothing grows
            lengths = [c.length for c in scene.cracks]
            self.radius = min(scene.mesh.size, 0.2 * min(lengths)) if lengths else 0.0
            self.increment = 0.0
        self.rule = fr.direction if fr is not None else "pole"
        # no crack starts within this many tip radii of a crack's ends (its tips, and its
        # mouths on a surface): the tip polygons judge the material there, and the field is
        # singular there (:meth:`_away`)
        self.clearance = fr.clearance if fr is not None else 3.0
        self.remove_loose = fr is not None and fr.loose_pieces == "remove"
        self.removed = np.zeros((0, 2))  # a point in each triangle of the pieces come off
        # the bonded inclusion contours, along which a crack may detach an inclusion
        self.contours = contour_paths(scene) if fr is not None else []
        self._site_cache: dict = {}  # contour -> its bond sites, for one mesh of its element
        self._sites_of = None  # (model, every bond site of its mesh)
        self.sides = fr.polygon if fr is not None else 12
        self.vertex_stress = fr.vertex_stress if fr is not None else "split"
        g = scene.grid
        self.extent = g.extent
        self.lines_x = g.x_lines()[1:-1]
        self.lines_y = g.y_lines()[1:-1]
        tol = 1e-9 * max(self.extent)
        # h = r / 10 within 1.2 r of every tip: the polygon's vertices then sample the field
        # some ten triangles from the tip (at r / 5 the mode I kinks scatter by +-5 deg), and
        # the crack faces behind at r
        tip_size = self.radius / 10
        self.cracks = CrackSet([seed_crack(c.start, c.end, "initial", 0, self.extent, tol)
                                for c in scene.cracks], self.extent, tip_size,
                               1.2 * self.radius, self.radius)
        self.load_control = not any(ld.kind == "displacement" for ld in scene.loads)
        self.history = CrackHistory(method=options.method)
        self.onsets: list = []
        self._surfaces = None  # cracks and stopped tips when the pieces were last checked
        self._free: list = []  # the pieces no support holds (closed crack faces may)
        self._free_nodes: list = []  # and those pieces' FreePiece
        self.removals: list = []  # (load step, the pieces that came off then)
        self._current_step = 0
        self.solver = None
        self.faces = None  # the crack faces of the current model
        self._secant_force = 0.0  # the largest force a secant solve judged its residual by
        self._off = np.zeros(0, dtype=np.int64)  # the current model's triangles come off
        self._pair_solver = None  # the crack pairs' solver, once faces are in contact
        self._remeshed: tuple = ()  # the elements meshed again since the last contact solve
        self._prob = None  # the crack pairs condensed, and for which model and pairs (key)
        self._prob_key = None
        self._prob_state: list = []  # the element keys it was condensed for
        self._states = None  # the crack pairs' positions and states at the last contact solve
        self.contact_history = ContactHistory(method="crack contact", tol=options.tol)

    # ------------------------------------------------------------------ the model
    def _build(self, previous=None):
        """Mesh (keeping the unchanged elements of ``previous``), split the crack faces, and
        build the model. Returns the unsplit mesh, the model, the faces and the elements
        whose mesh changed."""
        layout = self.cracks.layout() if self.cracks.cracks else None
        unsplit = build_mesh(self.scene, layout, reuse=previous)
        mesh, faces = split_crack_nodes(unsplit, unsplit.crack_edges)
        changed = () if previous is None else tuple(
            e for e, (m, p) in enumerate(zip(unsplit.elements, previous.elements))
            if m.key != p.key)
        model = Model(self.scene, mesh)
        self._along_sides(unsplit)
        # a piece can only come free when a crack reaches a free surface: a tip stopping
        # there, a crack starting from one, a new crack; the pieces come off are held again
        # on every new model
        surfaces = (len(self.cracks.cracks), sum(not b.active for b in self.cracks.branches))
        if surfaces != self._surfaces or len(self.removed) or self._free:
            free = self._free_pieces(model)
            off = self._come_off(model, free)
            for piece in off:
                model.hold(piece.nodes)
            self._off = np.concatenate([p.triangles for p in off] + [np.zeros(0, np.int64)])
            held = {id(p) for p in off}
            self._free_nodes = [p for p in free if id(p) not in held]
            self._free = [p.where for p in self._free_nodes]
            self._surfaces = surfaces
        if self._free and not len(faces):
            if not self.remove_loose or self._driven_free(model):
                raise self._mechanism("no support holds it")
            self._remove(model, "no support holds it", every=True)
        return unsplit, model, faces, changed

    def _along_sides(self, unsplit) -> None:
        """A crack along the side between two elements debonds their twin nodes there: the
        mesh marks those side edges as crack edges and the split separates them, which is
        all a solver needs that says so (``Solver.debonded_sides``: monolithic, and decm-fast
        and decm-direct, which give the pieces a crack cuts off an element coarse nodes).
        For the others (the paper's sweeps) the run stops here, by name."""
        if SOLVERS[self.options.method].debonded_sides:
            return
        for e, m in enumerate(unsplit.elements):
            if len(m.crack_edges) and (m.crack_edges < m.n_boundary).all(axis=1).any():
                r, c = divmod(e, unsplit.cols)
                raise UnsupportedError(
                    f"a crack runs along a side of element [{r}, {c}] (a crack between two "
                    "discrete elements debonds their twin nodes): not supported yet by "
                    f"{self.options.method!r}; use method = 'monolithic', or move the crack "
                    "off the element sides", self.history)

    def _free_pieces(self, model: Model) -> list:
        """The pieces the cracks cut out that no support holds (:class:`FreePiece`): closed
        crack faces may still hold them (:meth:`_crack_contact`)."""
        gm = model.mesh
        T = gm.triangles
        count, label = triangle_pieces(T, gm.n_nodes)
        if count == 1:
            return []
        fixed = model.fixed.reshape(-1, 2)
        free = []
        for piece in range(count):  # the few pieces
            nodes = np.flatnonzero(label == piece)
            p = gm.points[nodes]
            # the rigid motions (x, y, rotation) seen by the piece's fixed DOFs
            rows = [np.column_stack([np.ones(len(p)), np.zeros(len(p)), -p[:, 1]])[fixed[nodes, 0]],
                    np.column_stack([np.zeros(len(p)), np.ones(len(p)), p[:, 0]])[fixed[nodes, 1]]]
            A = np.concatenate(rows)
            if len(A) and np.linalg.matrix_rank(A / max(np.abs(A).max(), 1e-300)) == 3:
                continue
            tris = np.flatnonzero(np.isin(T[:, 0], nodes))
            elements = np.unique(gm.tri_element[tris])
            free.append(FreePiece(
                f"x {p[:, 0].min():.6g}..{p[:, 0].max():.6g}, y {p[:, 1].min():.6g}.."
                f"{p[:, 1].max():.6g} m, in elements "
                f"{[list(divmod(int(e), gm.cols)) for e in elements]}", nodes, tris,
                tuple(int(e) for e in elements)))
        return free

    def _come_off(self, model: Model, free: list) -> list:
        """The free pieces that hold a point of a piece removed before (a piece come off
        may since have been cut again: each of its parts is off)."""
        if not len(self.removed) or not free:
            return []
        gm = model.mesh
        tri = self._locate(model, self.removed)
        hit = np.zeros(len(gm.triangles), dtype=bool)
        hit[tri[tri >= 0]] = True
        return [p for p in free if hit[p.triangles].any()]

    def _driven_free(self, model: Model) -> bool:
        """Whether a free piece holds a driven DOF: it carries the load, and cannot come
        off."""
        driven = (model.prescribed(1.0) != 0).reshape(-1, 2).any(axis=1)
        return any(driven[p.nodes].any() for p in self._free_nodes)

    def _remove(self, model: Model, why: str, every: bool = False,
                near: tuple = ()) -> None:
        """A piece nothing holds comes off (``loose_pieces = "remove"``; none holds a
        driven DOF): its nodes are held where they started, so it carries nothing, and the
        run's solver moves to the model without it (the elements it lies in factorized
        again). The piece is the smallest of those holding a copy in ``near`` (the crack
        face pair whose change let it go, as the contact solve names it); where the solve
        names none (a slip that does not settle), the smallest of all goes first (a spall)
        and the solve is tried again, so that a larger piece its faces do hold (a column
        between the platens, held by friction) stays. ``every``: all of them (no crack face
        at all)."""
        gm = model.mesh
        elements = set()
        free = sorted(range(len(self._free_nodes)),
                      key=lambda i: len(self._free_nodes[i].triangles))
        named = [i for i in free if np.isin(near, self._free_nodes[i].nodes).any()]
        going = free if every else (named or free)[:1]
        for piece in (self._free_nodes[i] for i in going):
            log.warning("a piece the cracks cut out comes off (%s): %s", why, piece.where)
            model.hold(piece.nodes)
            self._off = np.concatenate([self._off, piece.triangles])
            cen = gm.points[gm.triangles[piece.triangles]].mean(axis=1)
            self.removed = np.concatenate([self.removed, cen])
            elements.update(piece.elements)
        self.removals.append((self._current_step, tuple(self._free[i] for i in going)))
        self._free = [self._free[i] for i in free if i not in going]
        self._free_nodes = [self._free_nodes[i] for i in free if i not in going]
        # the crack pairs' problem was condensed with those pieces free
        self._prob, self._prob_key, self._states = None, None, None
        self._remeshed = tuple(sorted(set(self._remeshed) | elements))
        if self._free:  # the others stand on their faces: the pairs' solver alone goes on
            return
        if self.solver is not None and self.solver.model is model:
            self.solver.remesh(model, tuple(sorted(elements)))
        else:  # the run's solver did not follow while the pieces stood on their faces
            self.solver = make_solver(model, self.options, comm=self.comm,
                                      progress=self.progress)

    def _mechanism(self, why: str, reason: Failure = Failure.UNRESTRAINED, history=None,
                   nodes: tuple = ()):
        return LoosePiece(
            f"the cracks cut out a piece that nothing holds (a mechanism): {self._free[0]}; "
            f"{why}", self.history if history is None else history, reason, nodes)

    # ------------------------------------------------------------------ the criterion
    def _stress(self, model: Model, u: np.ndarray, loads) -> np.ndarray:
        return model.stresses(u, loads.delta_T)

    @staticmethod
    def _locate(model: Model, q: np.ndarray) -> np.ndarray:
        """The triangle of the model's mesh holding each point ``q`` (k, 2); -1 for none."""
        gm = model.mesh
        lo, hi = q.min(axis=0), q.max(axis=0)
        return locate(q, gm.points, gm.triangles, near_triangles(
            0.5 * (lo + hi), float(0.5 * (hi - lo).max()) + 1e-12, gm.points, gm.triangles,
            gm.triangles_near(lo, hi)))

    def _material_at(self, model: Model, q: np.ndarray) -> np.ndarray:
        """What lies at each point ``q`` (k, 2): 1 a material that cracks, 0 one that never
        cracks, -1 none (a hole, or outside)."""
        gm = model.mesh
        tri = self._locate(model, q)
        out = np.full(len(q), -1, dtype=np.int64)
        inside = tri >= 0
        out[inside] = np.isfinite(self.f_t[gm.tri_material[tri[inside]]])
        return out

    def _checks(self, model: Model, stress: np.ndarray) -> list:
        """(crack, branch index, branch, TipCheck) of every growing tip."""
        gm = model.mesh
        out = []
        for ci, crack in enumerate(self.cracks.cracks):
            for bi, br in enumerate(crack.branches):
                if not br.active:
                    continue
                reach = 1.1 * self.radius  # the polygon, and the bond a radius along a contour
                near = gm.triangles_near(br.tip - reach, br.tip + reach)
                chk = check_tip(br.tip, br.heading, self.radius, self.sides, self.rule,
                                gm.points, gm.triangles, stress, gm.tri_material, self.f_t,
                                self.a, near, self.vertex_stress)
                if br.contour >= 0:
                    chk = self._on_contour(model, stress, br, chk, near)
                out.append((ci, bi, br, chk))
        return out

    def _on_contour(self, model: Model, stress: np.ndarray, br: Branch, chk: TipCheck,
                    near: np.ndarray) -> TipCheck:
        """The criterion at a tip on a bonded contour: the bond against the material.

        The bond is judged a tip radius ahead along the contour, in the tip's sense, or in
        both for a tip that has just arrived. When it is the more critical (its d the
        smaller), the tip runs along the contour: the inclusion detaches. When both senses
        are critical together (d within ``TIE`` of the traction's size, about f_t + |d|),
        the tip branches both ways. Otherwise the material's criterion stands, but a
        direction into an inclusion that never cracks is taken along the contour, the sense
        nearer it."""
        path = self.contours[br.contour]
        gm = model.mesh
        s0 = float(path.arc(br.tip[None, :])[0])
        senses = np.array([br.sense] if br.sense else [1, -1])
        db = bond_tractions(path, s0 + senses * self.radius, 0.5 * self.cracks.tip_size,
                            gm.points, gm.triangles, stress, near)
        ahead = np.array([math.atan2(*(sg * path.at(s0 + sg * 1e-9 * path.perimeter)[1])[::-1])
                          for sg in senses])
        k = int(np.argmin(db))
        log.debug("tip on contour %d at %s: bond d %s Pa (senses %s), material d %.4g Pa",
                  br.contour, br.tip, db, senses, chk.d)
        if db[k] < chk.d:
            # critical together: within TIE of the traction's size (about f_t + |d|)
            both = np.flatnonzero(db <= db[k] + TIE * (path.f_t + abs(db[k])))
            follows = tuple(int(senses[j]) for j in [k] + [j for j in both if j != k])
            return replace(chk, d=float(db[k]), R=0.0, critical=(), direction=float(ahead[k]),
                           kink=float(wrap_angle(ahead[k] - br.heading)), follows=follows)
        step = br.tip + self.cracks.tip_size * np.array([math.cos(chk.direction),
                                                         math.sin(chk.direction)])
        if not path.inside_cracks and self._material_at(model, step[None, :])[0] == 0:
            j = int(np.argmin(np.abs(wrap_angle(ahead - chk.direction))))
            return replace(chk, direction=float(ahead[j]),
                           kink=float(wrap_angle(ahead[j] - br.heading)), follows=(int(senses[j]),))
        return chk

    def _nucleation(self, model: Model, stress: np.ndarray):
        """Where a crack would start away from the cracks, or None: (the smallest d, the
        point, the direction).

        Among the triangles within ``TIE`` of the smallest d (relative to that circle's
        radius), the one nearest their common centroid is taken, so that a uniform field
        nucleates in the middle of the critical region, not at whichever triangle comes
        first."""
        if self.scene.fracture is None or not self.scene.fracture.nucleation:
            return None
        gm = model.mesh
        on_bond = self._bond_nucleation(model, stress)
        d = scan(stress, gm.tri_material, self.f_t, self.a)
        d[self._off] = np.inf  # the pieces come off carry nothing
        failing = np.flatnonzero(d < 0)  # the few triangles past the strength, if any
        if not len(failing):
            return on_bond
        cen = gm.points[gm.triangles[failing]].mean(axis=1)
        away = self._away(cen)
        failing, cen = failing[away], cen[away]
        if not len(failing):
            return on_bond
        df = d[failing]
        if on_bond is not None and on_bond.d < df.min():
            return on_bond
        k0 = int(np.argmin(df))
        s = stress[failing[k0]]
        R = math.hypot(0.5 * (s[0] - s[1]), s[2])
        near_set = np.flatnonzero(df <= df[k0] + TIE * max(R, 1e-300))
        mid = cen[near_set].mean(axis=0)
        j = int(near_set[np.argmin(((cen[near_set] - mid) ** 2).sum(axis=1))])
        k, point = int(failing[j]), cen[j]
        _, theta1, alpha = K.leon_planes(np.ascontiguousarray(stress[k:k + 1]),
                                         self.f_t[gm.tri_material[k:k + 1]],
                                         self.a[gm.tri_material[k:k + 1]])
        # the crack plane normal to the (tangency) plane normal: theta1 + alpha, + 90 deg
        return Nucleus(float(df[k0]), point, float(theta1[0] + alpha[0] + math.pi / 2))

    def _away(self, q: np.ndarray) -> np.ndarray:
        """Which points ``q`` lie clear of the cracks: farther than the nucleation
        clearance from every end of a crack (its tips, growing or stopped, and its mouths:
        where the field is singular and the tip polygons judge it), and farther than half a
        tip radius from the lines themselves (a straight stretch, such as a long initial
        crack along a platen, disturbs only the field next to it).

        A kink between two increments is a point of the line: were it kept clear like an
        end, the kinks of a few cracks grown through a small specimen (one every increment)
        would together cover all of it, and the material between the cracks could then
        carry any stress without cracking again."""
        near = self._to_lines(q)
        if near is None:
            return np.ones(len(q), dtype=bool)
        ends = np.array([p for c in self.cracks.cracks for p in crack_ends(c)])
        corner = np.sqrt(((q[:, None, :] - ends[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
        return (near > 0.5 * self.radius) & (corner > self.clearance * self.radius)

    def _to_lines(self, q: np.ndarray) -> np.ndarray | None:
        """Each point's distance to the nearest crack line, or None (no crack, no point)."""
        lines = [ln for c in self.cracks.cracks for ln in c.lines()]
        if not lines or not len(q):
            return None
        seg = np.concatenate([np.stack([ln[:-1], ln[1:]], axis=1) for ln in lines])
        near, _ = K.nearest_segment(np.ascontiguousarray(q), np.ascontiguousarray(seg[:, 0]),
                                    np.ascontiguousarray(seg[:, 1]))
        return near

    def _bond_nucleation(self, model: Model, stress: np.ndarray):
        """Where a bonded contour fails first, away from the cracks, or None: the midpoint
        of the contour segment whose traction (from the matrix triangle just outside it)
        lies farthest outside the bond's domain. The crack then lies along that segment."""
        if not self.contours:
            return None
        sites, owner, arc = self._bond_sites(model)
        db = sites.distance(stress)
        failing = np.flatnonzero(db < 0)  # the few sites past the bond's strength, if any
        failing = failing[self._away(sites.point[failing])]
        if not len(failing):
            return None
        k = int(failing[np.argmin(db[failing])])
        t = sites.tangent[k]
        return Nucleus(float(db[k]), sites.point[k].copy(), math.atan2(t[1], t[0]),
                       int(owner[k]), float(arc[k]))

    def _bond_sites(self, model: Model):
        """Every bonded contour segment's midpoint as a bond site (:class:`BondSites`), with
        its contour and arc parameter. The sites' triangles depend on the mesh only: each
        contour's are found again only when its element was meshed again (they are kept
        as the element's own triangle numbers)."""
        if self._sites_of is not None and self._sites_of[0] is model:
            return self._sites_of[1]  # the checks and the onset's bisection share one mesh
        gm = model.mesh
        start = gm.tri_start
        parts = []
        for ci, path in enumerate(self.contours):  # the bonded contours, one array op each
            m = gm.elements[path.element]
            kept = self._site_cache.get(ci)
            if kept is None or kept[0] != m.key:
                cum = path.cumulative
                mid = 0.5 * (cum[:-1] + cum[1:])
                own = np.arange(start[path.element], start[path.element + 1])
                site = bond_sites(path, mid, 0.5 * self.cracks.tip_size, gm.points,
                                  gm.triangles, own)
                local = np.where(site.triangle >= 0, site.triangle - start[path.element], -1)
                kept = (m.key, site, local, mid)
                self._site_cache[ci] = kept
            _, site, local, mid = kept
            parts.append((site, np.where(local >= 0, local + start[path.element], -1), mid,
                          ci))
        sites = BondSites(np.concatenate([p[0].point for p in parts]),
                          np.concatenate([p[0].tangent for p in parts]),
                          np.concatenate([p[1] for p in parts]),
                          np.concatenate([p[0].f_t for p in parts]),
                          np.concatenate([p[0].a for p in parts]))
        owner = np.concatenate([np.full(len(p[2]), p[3]) for p in parts])
        self._sites_of = (model, (sites, owner, np.concatenate([p[2] for p in parts])))
        return self._sites_of[1]

    def _nucleate(self, model: Model, nucleus: Nucleus, step: int):
        """Start a crack of one increment centred on the nucleus's point, both ends growing;
        or, when the point lies within one increment of a free surface (the domain's
        boundary, a hole), one growing inwards from the nearest point of that surface (a
        centred seed could reach across a curved surface). One on a bonded contour lies
        along it."""
        point, direction = nucleus.point, nucleus.direction
        h = 0.5 * self.increment
        t = np.array([math.cos(direction), math.sin(direction)])
        tol = 1e-9 * max(self.extent)
        if nucleus.contour >= 0:
            # along the contour segment it lies on, at most to the segment's ends, each end
            # a tip running along the contour
            path = self.contours[nucleus.contour]
            cum = path.cumulative
            k = min(int(np.searchsorted(cum, nucleus.arc, side="right")) - 1, len(cum) - 2)
            half = min(h, nucleus.arc - cum[k], cum[k + 1] - nucleus.arc)
            crack = seed_crack(path.at(nucleus.arc - half)[0], path.at(nucleus.arc + half)[0],
                               "nucleation", step, self.extent, tol)
            for br in crack.branches:
                br.contour = nucleus.contour
                br.sense = 1 if np.allclose(br.tip, crack.seed[1]) else -1
            self.cracks.cracks.append(crack)
            return
        a, b = point - h * t, point + h * t
        gm = model.mesh
        edges = free_surface_edges(gm.triangles)
        if len(edges):
            # a crack's own faces are no surface to start from: the nucleus lies farther
            # than half a tip radius from every crack line (:meth:`_away`), so the centred
            # seed (at most r long) never reaches one; and a seed from the
            # nearest face point along a direction nearly parallel to that face (the field
            # beside a crack gives its own direction again) would double the crack on top
            # of itself, a sliver the mesher refines without end (130,000 nodes in two
            # 100 x 50 mm elements of a prism), or an island a fraction of a millimetre
            # thick. The face edges are those on the crack lines, the two next to a tip
            # too (the tip's node is not split: its edges join a copy to the tip)
            on = self._to_lines(0.5 * (gm.points[edges[:, 0]] + gm.points[edges[:, 1]]))
            if on is not None:
                edges = edges[on > 1e-7 * max(self.extent)]
        mouth = False
        if len(edges):
            P = gm.points
            dist, k = K.nearest_segment(np.ascontiguousarray(point[None, :]),
                                        np.ascontiguousarray(P[edges[:, 0]]),
                                        np.ascontiguousarray(P[edges[:, 1]]))
            if dist[0] <= self.increment:
                p0, p1 = P[edges[k[0], 0]], P[edges[k[0], 1]]
                e = p1 - p0
                s = float(np.clip((point - p0) @ e / (e @ e), 0.0, 1.0))
                on = p0 + s * e
                inward = t if t @ (point - on) >= 0 else -t
                a, b, mouth = on, on + self.increment * inward, True
        self.cracks.cracks.append(seed_crack(a, b, "nucleation", step, self.extent, tol,
                                             mouth_at_start=mouth))

    def _onset(self, model: Model, before: tuple, after: tuple) -> float:
        """Where between two load states on one mesh (``(factor, stress)`` each) the
        smallest d reaches 0. The model is linear between changes, so the stresses are
        interpolated, and the fraction found by bisection (no solve)."""
        (f0, s0), (f1, s1) = before[:2], after

        def smallest(x):
            stress = np.ascontiguousarray(s0 + x * (s1 - s0))
            d = [c[3].d for c in self._checks(model, stress)]
            nuc = self._nucleation(model, stress)
            return min(d + [nuc[0] if nuc else math.inf])

        lo, hi = 0.0, 1.0
        if not smallest(lo) > 0:
            return f0
        for _ in range(32):  # to 2e-10 of the step
            mid = 0.5 * (lo + hi)
            if smallest(mid) > 0:
                lo = mid
            else:
                hi = mid
        return f0 + hi * (f1 - f0)

    # ------------------------------------------------------------------ the run
    def run(self) -> Run:
        """Every load step, each settled one crack change at a time (Fig. 32)."""
        factors = self.scene.steps.load_factors
        count = len(factors)
        steps = []
        self.times = {"remesh": 0.0, "solve": 0.0}
        if self.resume is not None:
            steps = list(self.resume.steps)
            self._restore(self.resume.carry)
        self.unsplit, self.model, self.faces, _ = self._build()
        # a structure that stands only on its crack faces is solved through them from the start
        self.solver = None if self._free else make_solver(
            self.model, self.options, comm=self.comm, progress=self.progress)
        self.peak = None
        model = self.model
        if self.resume is None:
            u0, _ = self._solve(0.0, 0)
            self.before = (0.0, self._stress(model, u0, model.loads(0.0)), u0)
        for k in range(len(steps) + 1, count + 1):
            try:
                steps.append(self._step(k, factors[k - 1]))
            except MeshError as err:
                if err.history is not None:
                    raise
                raise MeshError(f"step {k}, after {len(self.history.increments)} crack "
                                f"increments: {err}", self.history) from err
            if self.peak is not None:  # load control: the run ends at its peak
                break
            if self.checkpoint is not None and (self.comm is None or self.comm.rank == 0):
                self.checkpoint.save(steps, self._state())
            if self.progress is not None:
                self.progress(k, 0.0)
        crack_run = CrackRun(self.cracks.cracks, self.radius, self.increment, self.rule,
                             self.history, self.faces, self.onsets, self.peak,
                             list(self.removals))
        # the counts of the solver that solved last: the run's own, or the crack pairs'
        last = self.solver if self.solver is not None and not self._free \
            else self._pair_solver
        timings = {**last.timings, **self.times}
        return Run(method=last.name, backend=BACKEND, ranks=last.comm.size,
                   history=last.history, steps=steps, factorizations=last.factorizations,
                   global_factorizations=last.global_factorizations, timings=timings,
                   cracks=crack_run)

    def _state(self) -> CrackState:
        """What the next step starts from (for the checkpoint)."""
        return CrackState(self.cracks, self.history, self.onsets, self.before, self._states,
                          self.contact_history, self._free, self._surfaces, dict(self.times),
                          self.removed.copy(), list(self.removals), self._secant_force)

    def _restore(self, state: CrackState) -> None:
        """Continue from a saved :class:`CrackState` (before the model is built)."""
        if not isinstance(state, CrackState):
            raise SceneError("--resume", self.scene.name, "holds the checkpoint of a run "
                             "without cracks: run without --resume")
        self.cracks, self.history, self.onsets = state.cracks, state.history, state.onsets
        self.before, self._states = state.before, state.pair_states
        self.contact_history, self._free = state.contact_history, state.free
        self._surfaces, self.times = state.surfaces, dict(state.times)
        self.removed, self.removals = state.removed, list(state.removals)
        self._secant_force = state.secant_force

    def _solve(self, factor: float, step: int):
        """The field at ``factor`` on the current model: by the run's solver while the crack
        faces are free, through the crack face pairs once they touch."""
        t0 = time.perf_counter()
        model = self.model
        try:
            if model.nonlinear:  # the secant iterations converge before the tips are checked
                out = self._secant_solve(model, factor, step)
                self._secant_force = max(self._secant_force, float(np.linalg.norm(
                    model.stiffness_product(out[0]))))
                self.times["solve"] += time.perf_counter() - t0
                return out
            u = None if self._free else \
                self.solver.solve(model.loads(factor), model.prescribed(factor))
            out = self._crack_contact(model, self.faces, u, factor, step)
        except LoosePiece as err:
            if not self.remove_loose or not self._free or self._driven_free(model):
                raise
            self._remove(model, str(err).rsplit("; ", 1)[-1], near=err.nodes)
            return self._solve(factor, step)
        self.times["solve"] += time.perf_counter() - t0
        return out

    def _secant_solve(self, model: Model, factor: float, step: int):
        """The secant iterations of the effective laws with the crack faces free, then, while
        faces touch, secant iterations around the contact solve: the contact pairs are
        condensed through the solver, so it is factorized at the state each contact solve
        uses, and the state follows the contact field until it changes by less than tol.
        Where a piece stands on its crack faces only, every solve is a contact one."""
        opts = self.options
        if self._free:  # a piece stands on its faces only: every solve is a contact one,
            # the crack pairs' problem following the elements whose state changed
            secant = None
            out = self._crack_contact(model, self.faces, None, factor, step)
            u = out[0]
        else:
            # the residual of a structure whose loaded pieces have all come off is judged
            # against a thousandth of the largest force of the run, not its own (none)
            secant = SecantIteration(self.solver, opts.secant, opts.tol, opts.max_secant,
                                     force_floor=1e-3 * self._secant_force)
            u = secant.solve(lambda: model.loads(factor), model.prescribed(factor))
            self._secant_force = max(self._secant_force, secant.force_scale)
            self.secant_iterations += secant.history.iterations
            out = self._crack_contact(model, self.faces, u, factor, step)
            if out[1] is None:
                return out
        delta_T = model.loads(factor).delta_T
        changes = []
        # the fixed point of field -> its moduli -> the contact field of that state,
        # accelerated as the free iterations are; the state is the moduli of x, the field
        # returned always a contact solve's own. The pairs stay condensed at the state they
        # were condensed at, the state's change a load on it (initial-stiffness steps), for
        # CONDENSE_EVERY iterations, then are condensed at every state; not under a
        # temperature change, whose loads follow the state.
        x, mixer = u, Anderson(ANDERSON_DEPTH)
        for k in range(opts.max_secant):
            state = model.secant_state()
            changes.append(float(np.abs(model.secant_moduli(out[0], delta_T)[:, 1]
                                        - state).max(initial=0.0)))
            corrected = self._prob is not None and self._prob.correction is not None
            if changes[-1] <= opts.tol and (not corrected or float(
                    np.abs(out[0] - x).max()) <= opts.tol * _scale(out[0])):
                if secant is not None:
                    secant.factorize_state()
                return out
            x = mixer.next(x, out[0] - x)
            model.set_secant(model.secant_moduli(x, delta_T)[:, 1], opts.tol)
            self.secant_iterations += 1
            frozen = not delta_T and k + 1 < CONDENSE_EVERY
            if k + 1 == CONDENSE_EVERY:
                mixer.restart()  # the map changes: condensed at every state from now on
            out = self._crack_contact(model, self.faces, None if self._free else out[0],
                                      factor, step, x if frozen else None)
            if out[1] is None and not self._free:  # the faces opened: the free iterations
                if secant is not None:
                    secant.factorize_state()
                return self._secant_solve(model, factor, step)
        if secant is not None:
            secant.history.changes.extend(changes)
        raise ConvergenceError(f"step {step}: the secant state with the crack faces in contact "
                               f"still changes by {changes[-1]:.3g} after {opts.max_secant} "
                               "iterations", self.history if secant is None else secant.history,
                               Failure.MAX_CYCLES)

    def _step(self, k: int, factor: float) -> LoadStep:
        """Load step ``k``: solve, check every tip and scan; while the smallest d < 0 change
        one thing and solve again. Returns the step's record (under load control, at the
        first onset, the record of the peak)."""
        self._current_step = k
        incs = self.history.increments
        max_inc = self.scene.fracture.max_increments if self.scene.fracture is not None else 0
        n_inc, updated = 0, set()
        while True:
            ts = time.perf_counter()
            u, contact = self._solve(factor, k)
            tc = time.perf_counter()
            model = self.model
            loads = model.loads(factor)
            if self.scene.fracture is None:
                smallest = math.inf
                break
            stress = self._stress(model, u, loads)
            checks = self._checks(model, stress)
            nuc = self._nucleation(model, stress)
            if n_inc:  # the solve and the criterion belong to the increment before
                incs[-1] = replace(incs[-1], solve_seconds=tc - ts,
                                   check_seconds=time.perf_counter() - tc)
            smallest = min([c[3].d for c in checks] + [nuc[0] if nuc else math.inf])
            if not smallest < 0:
                break
            if n_inc >= max_inc:
                self.history.steps.append(CrackStep(n_inc, len(checks), smallest,
                                                    tuple(sorted(updated))))
                raise ConvergenceError(
                    f"step {k}: the cracks still grow after max_increments = {max_inc} "
                    f"increments (smallest d = {smallest:.4g} Pa); the history is in "
                    ".history", self.history, Failure.MAX_INCREMENTS)
            if n_inc == 0:  # the first change since the last step: where it began
                self._record_onset(k, factor, checks, nuc, stress, u)
                if self.load_control:
                    # under a load that does not fall as the cracks open, growth does not
                    # stop: the onset is the peak, and the run ends there
                    self.peak = self.onsets[-1]
                    log.info("load control: the cracks start at load factor %.6g of step %d; "
                             "the run ends at this peak", self.peak.factor, k)
                    self.history.steps.append(CrackStep(0, len(self.cracks.tips), 0.0, ()))
                    p = self.peak
                    return verified(LoadStep(k, p.factor, model.loads(p.factor),
                                             model.prescribed(p.factor), p.u, 0,
                                             model.tables(), model=model),
                                    model, self.options, self.history)
            updated.update(self._grow(k, n_inc, checks, nuc))
            n_inc += 1
        self.history.steps.append(CrackStep(n_inc, len(self.cracks.tips), smallest,
                                            tuple(sorted(updated))))
        if self.scene.fracture is not None:
            self.before = (factor, stress, u)
        return verified(LoadStep(k, factor, loads, model.prescribed(factor), u, n_inc,
                                 model.tables(), contact, model=model),
                        model, self.options, self.history)

    def _record_onset(self, k, factor, checks, nuc, stress, u) -> None:
        """Where and at which load factor this step's first change began (:class:`Onset`)."""
        f0, _, u_before = self.before
        onset = self._onset(self.model, self.before, (factor, stress))
        tip = min(checks, key=lambda c: c[3].d) if checks else None
        first = ("tip", tip[2].tip.copy()) if tip is not None and (
            nuc is None or tip[3].d <= nuc[0]) else ("nucleation", nuc[1].copy())
        u_onset = u_before + (onset - f0) / (factor - f0) * (u - u_before)
        self.onsets.append(Onset(k, onset, u_onset, self.model, *first, self.model.tables()))

    def _grow(self, k: int, n_inc: int, checks: list, nuc) -> tuple:
        """One change (grow the most critical tip, or start a crack), the elements it
        reaches meshed again and the solver moved to the new model; returns those
        elements."""
        t0 = time.perf_counter()
        inc = self._change(self.model, checks, nuc, k)
        before = self.model
        self.unsplit, self.model, self.faces, changed = self._build(self.unsplit)
        if before.nonlinear:  # the elements not remeshed keep their secant state
            base = self.scene.material_table
            gone = set(changed)
            self.model.restore_tables(tuple(base if e in gone else before.table(e)
                                            for e in range(before.n_elements)))
        self._remeshed = tuple(sorted(set(self._remeshed) | set(changed)))
        t1 = time.perf_counter()
        # the run's solver follows while the structure stands without its crack faces (a
        # piece no support holds makes it singular: the pairs' solver alone carries on)
        try:
            done = None if self._free or self.solver is None else \
                self.solver.remesh(self.model, changed)
        except SingularMatrixError as err:
            raise ConvergenceError(
                f"step {k}: after the increment the structure is not held ({err}); the "
                "cracks may have cut out a piece that nothing holds", self.history,
                Failure.UNRESTRAINED) from err
        self.times["remesh"] += time.perf_counter() - t0
        self.history.increments.append(Increment(
            k, *inc, changed, 0 if done is None else done.factorizations, t1 - t0,
            0.0 if done is None else done.seconds))
        log.info("step %d, increment %d: crack %d branch %d, d = %.4g Pa, kink %.2f deg; %d "
                 "elements meshed again", k, n_inc + 1, inc[0], inc[1], inc[2],
                 math.degrees(inc[4]), len(changed))
        return changed

    def _change(self, model: Model, checks: list, nuc, step: int) -> tuple:
        """Grow the most critical tip, or start a crack where the scan found one."""
        best = min(checks, key=lambda c: c[3].d) if checks else None
        if best is not None and (nuc is None or best[3].d <= nuc[0]):
            ci, bi, br, chk = best
            if chk.follows:
                self._follow(ci, br, chk.follows, step)
                return ci, bi, chk.d, chk.direction, chk.kink
            forked = []
            if chk.fork is not None and br.may_fork:  # a bifurcation: both planes grow
                br.may_fork = False
                forked = [Branch([br.points[-2].copy(), br.tip.copy()], step, may_fork=False)]
                log.info("step %d: crack %d branch %d bifurcates at %s (%.2f and %.2f deg)",
                         step, ci, bi, br.tip, math.degrees(chk.direction),
                         math.degrees(chk.fork))
            for b, direction in zip([br] + forked, (chk.direction, chk.fork)):
                self.cracks.grow(b, direction, self.increment, self.lines_x, self.lines_y,
                                 step, lambda q: self._material_at(model, q),
                                 lambda p, q: first_crossing(self.contours, p, q,
                                                             0.5 * self.cracks.tip_size))
            self.cracks.cracks[ci].branches.extend(forked)
            return ci, bi, chk.d, chk.direction, chk.kink
        self._nucleate(model, nuc, step)
        return len(self.cracks.cracks) - 1, -1, nuc.d, nuc.direction, 0.0

    def _follow(self, ci: int, br: Branch, senses: tuple, step: int) -> None:
        """Run the tip ``br`` of crack ``ci`` along its contour, one increment in each of
        ``senses``: with two, a new branch starts at the tip for the second (a bifurcation).
        A tip meeting another crack point on the contour stops there, as does a tip that
        was waiting at that point."""
        path = self.contours[br.contour]
        tol = 1e-9 * max(self.extent)
        crack = self.cracks.cracks[ci]
        before, start = br.points[-2].copy(), br.tip.copy()
        for j, sense in enumerate(senses):
            b = br
            if j:  # the new branch grows from the tip as it was, heading as it came
                b = Branch([before, start], step, contour=br.contour)
                crack.branches.append(b)
            pts = np.concatenate([np.array(ln) for c in self.cracks.cracks for ln in c.lines()])
            on = path.distance(pts)[0] <= tol
            self.cracks.follow(b, path, br.contour, sense, self.increment, path.arc(pts[on]),
                               self.lines_x, self.lines_y, step)
            if b.stopped == "joined":
                for other in self.cracks.branches:
                    if other.active and np.abs(other.tip - b.tip).max() <= tol:
                        other.stopped = "joined"

    def _crack_contact(self, model: Model, faces: CrackFaces, u: np.ndarray | None,
                       factor: float, step: int, iterate: np.ndarray | None = None):
        """The field with contact on the crack faces (Section 2.1), and the pairs' record.

        While every face stays open the free solve ``u`` is the answer. Where faces would
        overlap, the structure is condensed onto those crack face pairs (:mod:`~decm_fast.
        contact.crack_faces`) and the pairs settled one change at a time, as the twin pairs
        are: closed faces stick or slip by Coulomb (``crack_friction``), open ones carry
        nothing. Only the pairs that close are condensed (4 solves each): those closed at
        the last contact solve, those the free solve overlaps, and any the contact solve
        then overlaps, added until none does. A piece no support holds (``u`` is None) is
        held through all its pairs.

        ``iterate``: a secant iterate whose moduli the model now has; the pairs' condensation
        at an earlier state is then kept, and the state's change comes in as a load
        (:meth:`_settle_managed`)."""
        if not len(faces):
            return u, None
        pairs, normals, kept = crack_pairs(faces, self._friction(faces), model.fixed)
        if not len(pairs):
            if self._free:
                raise self._mechanism("no crack face pair touches it")
            return u, None
        if u is None:
            managed = np.ones(len(pairs), dtype=bool)
            gap = np.full(len(pairs), -1.0)
        else:
            gap = faces.opening(u)[kept]
            managed = self._closed_before(pairs) | (gap < -COMPENETRATION * _scale(u))
        if not managed.any():
            return u, None
        while True:
            u_new, sol, ps, sub = self._settle_managed(model, pairs, normals, managed, gap,
                                                       factor, step, iterate)
            opening = faces.opening(u_new)[kept]
            more = ~managed & (opening < -COMPENETRATION * _scale(u_new))
            if not more.any():
                break
            managed |= more
            gap = np.where(managed, np.minimum(gap, opening), gap)
        self._states = (sub.points.copy(), ps)
        return u_new, _full_record(len(pairs), managed, ps, sol, opening, faces, kept, u_new)

    def _friction(self, faces: CrackFaces) -> np.ndarray:
        """The Coulomb coefficient of each crack face pair: an initial crack's own
        ``friction`` on its segment, the crack friction elsewhere."""
        fr = self.scene.fracture
        mu = np.full(len(faces.a), fr.crack_friction if fr is not None else 0.6)
        own = [c for c in self.scene.cracks if c.friction is not None]
        if own and len(mu):
            a = np.array([c.start for c in own], dtype=float)
            b = np.array([c.end for c in own], dtype=float)
            dist, which = K.nearest_segment(np.ascontiguousarray(faces.points), a, b)
            on = dist <= 1e-9 * max(self.extent)
            mu[on] = np.array([c.friction for c in own])[which[on]]
        return mu

    def _closed_before(self, pairs) -> np.ndarray:
        """The pairs closed at the last contact solve (matched by position)."""
        if self._states is None:
            return np.zeros(len(pairs), dtype=bool)
        old_points, old = self._states
        j, same = _match(pairs.points, old_points, 1e-9 * max(self.extent))
        return same & (old.state[j] != OPEN)

    def _settle_managed(self, model, pairs, normals, managed, gap, factor, step,
                        iterate=None):
        """Condense and settle the managed pairs; the field with them, their solution and
        states, and their Pairs.

        Where a secant state changed elements since the pairs were condensed, they are
        condensed again; or, given the ``iterate`` whose moduli the model has, the
        condensation stays and the change comes in as the force ``(K_c - K) x``
        (:meth:`~decm_fast.contact.PairProblem.set_correction`): condensing costs a solve
        per pair DOF, four-fifths of a law prism's run when it was done every iteration."""
        sub = pairs.select(managed)
        key = (id(model), managed.tobytes())
        prob = self._prob if self._prob is not None and self._prob_key == key else None
        # the last pairs' solver follows the model and the pairs now managed, keeping the
        # factorizations of the elements whose mesh and DOF pattern did not change
        remeshed = None if self._pair_solver is None else (self._pair_solver, self._remeshed)
        keys = [model.element_key(e) for e in range(model.n_elements)]
        try:
            if prob is None:
                prob = CrackFaceProblem(model, sub, normals[managed], self.options, self.comm,
                                        remeshed)
                self._prob, self._prob_key, self._remeshed = prob, key, ()
                self._prob_state = keys
            elif keys != self._prob_state and iterate is None:
                # a secant state changed some elements since: condensed at it again
                prob.update([e for e, (a, b) in enumerate(zip(keys, self._prob_state))
                             if a != b])
                self._prob_state = keys
            prob.set_correction(None if keys == self._prob_state else
                                model.reactions(iterate, None, tables=prob.tables)
                                - model.reactions(iterate, None))
        except SingularMatrixError:
            if self._free:
                raise self._mechanism("its crack faces cannot hold it") from None
            raise
        self._pair_solver = prob.solver
        ps = self._pair_states(sub, gap[managed])
        try:
            sol, _ = SETTLES[self.options.contact](prob, ps, step, factor, self.contact_history,
                                                   self.options.tol, self.options.max_cycles,
                                                   model.thickness)
        except ConvergenceError as err:
            if self._free and err.reason is Failure.UNRESTRAINED:
                pair = getattr(err, "pair", -1)
                nodes = (int(sub.a[pair]), int(sub.b[pair])) if pair >= 0 else ()
                raise self._mechanism("its crack faces open: they cannot hold it",
                                      history=err.history, nodes=nodes) from err
            if self._free and err.reason in (Failure.MAX_CYCLES, Failure.CHATTERING):
                raise self._mechanism("the contact on its crack faces does not settle (it "
                                      "slides on): they do not hold it", err.reason,
                                      err.history) from err
            raise
        prescribed = model.prescribed(factor).copy()
        prescribed[prob.P] = prob.to_global(sol.u)
        return prob.solver.solve(prob.loads(factor), prescribed), sol, ps, sub

    def _pair_states(self, pairs, gap: np.ndarray) -> PairStates:
        """The crack pairs' states to start from: those of the last contact solve where a
        pair is still there (same position), else closed where the open solve overlaps."""
        ps = PairStates.at_rest(pairs)
        ps.state[:] = np.where(gap < 0, STICK, OPEN)
        if self._states is not None:
            old_points, old = self._states
            j, same = _match(pairs.points, old_points, 1e-9 * max(self.extent))
            for name in ("state", "debonded", "offset_t", "friction_force", "slip_ref", "sense"):
                getattr(ps, name)[same] = getattr(old, name)[j[same]]
        return ps


def _scale(u: np.ndarray) -> float:
    return max(float(np.abs(u).max()), 1e-300)


def _match(points: np.ndarray, old: np.ndarray, tol: float):
    """For each point the nearest of ``old``, and whether it is the same point (within tol)."""
    if not len(old):
        return np.zeros(len(points), dtype=np.int64), np.zeros(len(points), dtype=bool)
    d = np.abs(points[:, None, :] - old[None, :, :]).max(axis=2)
    j = d.argmin(axis=1)
    return j, d[np.arange(len(j)), j] <= tol


def _full_record(n, managed, ps, sol, opening, faces, kept, u) -> ContactStep:
    """The record of every crack face pair: the managed ones' states and forces, the others
    open with their opening from the field, carrying nothing."""
    rec = step_record(ps, sol)
    slide = faces.sliding(u)[kept]
    out = ContactStep(state=np.full(n, OPEN), debonded=np.zeros(n, dtype=bool), gap=opening,
                      slip=slide, normal_force=np.zeros(n), tangential_force=np.zeros(n))
    for name in ("state", "debonded", "gap", "slip", "normal_force", "tangential_force"):
        getattr(out, name)[managed] = getattr(rec, name)
    return out


__all__ = ["CrackHistory", "CrackRun", "CrackStep", "CrackingAnalysis", "Increment", "Onset",
           "TipCheck", "tip_checks"]
