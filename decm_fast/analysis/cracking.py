"""Crack propagation in load steps: the loop of the paper's Fig. 32.

1. Impose load step k (displacement control: the driven edges' displacements; load control
   works the same way with the loads).
2. Solve.
3. Compute d at every crack tip (:mod:`decm_fast.fracture.criterion`), then the nucleation
   scan over every triangle of every crackable material, away from the tips
   (:mod:`decm_fast.fracture.nucleation`).
4. While the smallest d < 0: grow that tip by one increment (:mod:`decm_fast.fracture.
   growth`, or start a crack where the scan found it), remesh the elements the change
   crosses, hand them to the solver and solve again. One change at a time, as the paper
   aligns one pair at a time.
5. Go to the next step.

In load control the run ends at the first onset: the peak, whose load factor is found
between the last two steps (:class:`~.crack_records.Onset`); with cohesive faces it goes
on, the faces carrying the load past the onset, until a step finds no equilibrium. ``max_increments`` bounds the
changes per step; reaching it raises :class:`~decm_fast.errors.ConvergenceError` with the
history of the increments. Only the elements a change crosses are meshed again
(:func:`~decm_fast.mesh.build_mesh` keeps the others' meshes), and the solver keeps every
other element's factorization (:meth:`~decm_fast.solvers.Solver.remesh`).

Free crack faces are traction-free while they open (cohesive ones carry the softening
curve, :mod:`decm_fast.fracture.cohesive_faces`). Once faces would overlap, every solve goes
through the crack face pairs, with the Section 2.1 laws: closed faces stick or slip by
Coulomb (``crack_friction``), open ones carry nothing (:mod:`decm_fast.contact.crack_faces`).
A piece the cracks cut out that no support holds is solved through the pairs too: closed
crack faces may hold it (a wedge in compression, sliding with friction); if they open, or
no face touches it, it is reported as a mechanism, by name (:mod:`.free_pieces`). Effective
laws iterate their secant state around these solves (:mod:`.crack_secant`).

Bonded inclusion contours (:mod:`decm_fast.fracture.contours`) take part in both checks:
the scan judges every contour segment by its bond, and a tip that lands on a contour runs
along it while the bond is the more critical (detachment). A tip branches where both of
its ways are critical together: both tangency planes of the pole rule in the material, or
both ways along a contour it has just reached. A tip that meets another crack stops on it.

Everything the loop changes is its :class:`~.crack_state.CrackState`, which a checkpoint
saves after every load step.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..contact.crack_faces import ContactField, CrackFaceContact
from ..contact.opening import CrackControl
from ..contact.pair_frames import junction_pairs
from ..contact.pair_memory import twin_points
from ..contact.laws import BONDED, OPEN, SLIP
from ..contact.settle import ContactStep
from ..errors import ConvergenceError, Failure, MeshError, SingularMatrixError, UnsupportedError
from ..fracture.cracks import CrackSet
from ..fracture.criterion import CheckedTip, TipCriterion, onset_fraction
from ..fracture.growth import grow_tip
from ..fracture.interfaces import InterfaceRule, InterfaceTractions
from ..fracture.nucleation import Nucleation, Nucleus
from ..fracture.setup import FractureSetup
from ..fracture.tips import TipCheck
from ..mesh import GridMesh, build_mesh, split_twins
from ..mesh.cracks import CrackFaces, split_crack_nodes
from ..mesh.twins import faces_across
from ..model import Model
from ..scene import Scene, SolverOptions
from ..solvers import BACKEND, SOLVERS, make_solver
from .checkpoint import Checkpoint, Saved
from .crack_records import (
    CrackHistory,
    CrackRun,
    CrackStep,
    Increment,
    Onset,
    StepField,
    cohesive_steps,
)
from .crack_secant import CONDENSE_EVERY, secant_solve
from .crack_state import CrackState
from .equilibrium import verified
from .free_pieces import LoosePiece
from .records import LoadStep, Run

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CrackMesh:
    """The mesh of a crack pattern: before the crack faces are split (``unsplit``) and
    after, the crack faces, and the elements whose mesh changed from the previous one."""

    unsplit: GridMesh
    mesh: GridMesh
    faces: CrackFaces
    changed: tuple


def crack_mesh(scene: Scene, cracks: CrackSet, previous: GridMesh | None = None) -> CrackMesh:
    """Mesh ``scene`` with ``cracks`` (keeping the unchanged elements of ``previous``, an
    unsplit mesh) and split the crack faces."""
    layout = cracks.layout() if cracks.cracks else None
    unsplit = build_mesh(scene, layout, reuse=previous)
    mesh, faces = split_crack_nodes(unsplit, unsplit.crack_edges, junction_pairs(scene))
    changed = () if previous is None else tuple(
        e for e, (m, p) in enumerate(zip(unsplit.elements, previous.elements))
        if m.key != p.key)
    return CrackMesh(unsplit, mesh, faces, changed)


def tip_checks(scene: Scene, factor: float = 1.0, method: str | None = None
               ) -> list[CheckedTip]:
    """The criterion at every tip of the scene's initial cracks under its loads at
    ``factor``, nothing grown: one :class:`~decm_fast.fracture.criterion.CheckedTip` per
    tip. Not for a scene with contact or cohesive interfaces (its solves are pair solves:
    run it instead)."""
    if scene.relaxed_sides():
        raise UnsupportedError("tip_checks solves without the interfaces' pairs: run the "
                               "scene instead")
    scene = scene.with_solver(method=method)
    analysis = CrackingAnalysis(scene, scene.solver)
    analysis.remesh()
    state = analysis.state
    model = state.model
    solver = make_solver(model, scene.solver)
    loads = model.loads(factor)
    u = solver.solve(loads, model.prescribed(factor))
    return analysis.criterion.check(model.mesh, state.cracks, model.stresses(u, loads.delta_T))


class CrackingAnalysis:
    """The load steps of a scene with ``[fracture]`` or ``[[cracks]]``: the loop of Fig. 32
    over its parts (the criterion at the tips, the nucleation scan, the contact on the crack
    faces), on one :class:`~.crack_state.CrackState` (``state``)."""

    def __init__(self, scene: Scene, options: SolverOptions, comm=None, progress=None,
                 checkpoint: Checkpoint | None = None, resume: Saved | None = None,
                 condense_every: int = CONDENSE_EVERY):
        """``checkpoint`` keeps the state after every load step; ``resume`` (a state it
        saved) continues after the last step saved. ``condense_every``: the secant
        iterations around a contact solve keep the crack pairs' condensation for so many
        iterations (:mod:`.crack_secant`)."""
        self.scene = scene
        self.options = options
        self.comm = comm
        self.progress = progress
        self.checkpoint = checkpoint
        self.resume = resume
        self.condense_every = condense_every
        self.setup = FractureSetup.of(scene)
        self.criterion = TipCriterion(self.setup)
        self.nucleation = Nucleation(self.setup)
        self.contact = CrackFaceContact.of(scene, options, comm)
        # a tip reaching a contact or cohesive interface runs along it or crosses it
        self.interfaces = InterfaceRule(scene, self.setup.radius, self.setup.increment,
                                        self.setup.radius / 10) \
            if scene.fracture is not None and scene.relaxed_sides() else None
        # under load control free faces end the run at the first onset (the peak); cohesive
        # faces carry on, and past the peak a step has no equilibrium (the faces' settle
        # stops there, naming the step)
        cohesive = scene.fracture is not None and scene.fracture.cohesive
        self.load_control = not cohesive and not any(ld.kind == "displacement"
                                                     for ld in scene.loads)
        self.state = resume.carry if resume is not None else CrackState.start(
            self.setup.initial_cracks(scene), options.method, options.tol)

    # ------------------------------------------------------------------ the run
    def run(self) -> Run:
        """Every load step, each settled one crack change at a time (Fig. 32)."""
        st = self.state
        factors = self.scene.steps.load_factors
        steps = [] if self.resume is None else list(self.resume.steps)
        self.remesh()
        # a structure that stands only on its crack faces, or on its interfaces' twin pairs,
        # is solved through them from the start
        st.solver = None if self._pairs_only() else make_solver(
            st.model, self.options, comm=self.comm, progress=self.progress)
        if self.contact.controlled and st.contact.control is None:
            st.contact.control = CrackControl.of(self.scene.steps.control)
        st.peak = None
        model = st.model
        if self.resume is None:
            u0 = self.solve(0.0, 0).u
            st.before = StepField(0.0, model.stresses(u0, model.loads(0.0).delta_T), u0)
        for k in range(len(steps) + 1, len(factors) + 1):
            try:
                steps.append(self._step(k, factors[k - 1]))
            except MeshError as err:
                if err.history is not None:
                    raise
                raise MeshError(f"step {k}, after {len(st.history.increments)} crack "
                                f"increments: {err}", st.history) from err
            if st.peak is not None:  # load control: the run ends at its peak
                break
            if self.contact.controlled and steps[-1].factor >= 1.0:
                break  # the opening control reached the full load
            if self.checkpoint is not None and (self.comm is None or self.comm.rank == 0):
                self.checkpoint.save(steps, st)
            if self.progress is not None:
                self.progress(k, 0.0)
        s = self.setup
        crack_run = CrackRun(st.cracks.cracks, s.radius, s.increment, s.rule, st.history,
                             st.faces, st.onsets, st.peak, list(st.pieces.removals),
                             cohesive_steps({k: v for k, v in st.contact.face_steps.items()
                                             if k > 0}, st.cracks.cracks), st.twins)
        # the counts of the solver that solved last: the run's own, or the crack pairs'
        last = st.solver if st.solver is not None and not st.pieces.free else st.contact.solver
        timings = {**last.timings, **st.times}
        return Run(method=last.name, backend=BACKEND, ranks=last.comm.size,
                   history=last.history, steps=steps, factorizations=last.factorizations,
                   global_factorizations=last.global_factorizations, timings=timings,
                   cracks=crack_run)

    def _step(self, k: int, factor: float) -> LoadStep:
        """Load step ``k``: solve, check every tip and scan; while the smallest d < 0 change
        one thing and solve again. Returns the step's record (under load control, at the
        first onset, the record of the peak)."""
        st = self.state
        st.step = k
        incs = st.history.increments
        n_inc, updated = 0, set()
        while True:
            ts = time.perf_counter()
            field = self.solve(factor, k, advance=n_inc == 0)
            if field.factor is not None:  # the opening control found this step's factor
                factor = field.factor
            tc = time.perf_counter()
            model = st.model
            loads = model.loads(factor)
            if self.scene.fracture is None:
                smallest = math.inf
                break
            stress = model.stresses(field.u, loads.delta_T)
            checks, nucleus = self.check(model, stress)
            if n_inc:  # the solve and the criterion belong to the increment before
                incs[-1] = replace(incs[-1], solve_seconds=tc - ts,
                                   check_seconds=time.perf_counter() - tc)
            smallest = _smallest(checks, nucleus)
            if not smallest < 0:
                break
            if n_inc >= self.setup.max_increments:
                st.history.steps.append(CrackStep(n_inc, len(checks), smallest,
                                                  tuple(sorted(updated))))
                raise ConvergenceError(
                    f"step {k}: the cracks still grow after max_increments = "
                    f"{self.setup.max_increments} increments (smallest d = {smallest:.4g} "
                    "Pa); the history is in .history", st.history, Failure.MAX_INCREMENTS)
            if n_inc == 0:  # the first change since the last step: where it began
                self._record_onset(k, factor, checks, nucleus, stress, field.u)
                if self.load_control:
                    # under a load that does not fall as the cracks open, growth does not
                    # stop: the onset is the peak, and the run ends there
                    p = st.peak = st.onsets[-1]
                    log.info("load control: the cracks start at load factor %.6g of step %d; "
                             "the run ends at this peak", p.factor, k)
                    st.history.steps.append(CrackStep(0, len(st.cracks.tips), 0.0, ()))
                    return verified(LoadStep(k, p.factor, model.loads(p.factor),
                                             model.prescribed(p.factor), p.u, 0,
                                             model.tables(), model=model),
                                    model, self.options, st.history)
            updated.update(self.change(k, n_inc, checks, nucleus, field.interfaces))
            n_inc += 1
        st.history.steps.append(CrackStep(n_inc, len(st.cracks.tips), smallest,
                                          tuple(sorted(updated))))
        if self.scene.fracture is not None:
            st.before = StepField(factor, stress, field.u)
        return verified(LoadStep(k, factor, loads, model.prescribed(factor), field.u, n_inc,
                                 model.tables(), field.contact, model=model,
                                 interfaces=field.interfaces),
                        model, self.options, st.history)

    # ------------------------------------------------------------------ solve
    def solve(self, factor: float, step: int, advance: bool = False) -> ContactField:
        """The field at ``factor`` on the current model: by the run's solver while the crack
        faces are free, through the crack face pairs once they touch. A piece that nothing
        holds comes off here, where the scene lets it, and the solve is made again.
        ``advance``: under the opening control, the step's first solve, which advances the
        pairs' jumps and finds the factor (the others hold that advance)."""
        st = self.state
        t0 = time.perf_counter()
        model = st.model
        try:
            if model.nonlinear:  # the secant iterations converge before the tips are checked
                out = secant_solve(st, self.options, lambda u, x: self._contact(
                    model, u, factor, step, x), factor, step, self.condense_every)
                st.secant_force = max(st.secant_force, float(np.linalg.norm(
                    model.stiffness_product(out.u))))
                st.times["solve"] += time.perf_counter() - t0
                return out
            u = None if self._pairs_only() else \
                st.solver.solve(model.loads(factor), model.prescribed(factor))
            out = self._contact(model, u, factor, step, advance=advance)
        except LoosePiece as err:
            if not self.setup.remove_loose or not st.pieces.free or st.pieces.driven(model):
                raise
            self._remove(model, str(err).rsplit("; ", 1)[-1], near=err.nodes)
            return self.solve(factor, step, advance)
        st.times["solve"] += time.perf_counter() - t0
        return out

    def _contact(self, model: Model, u: np.ndarray | None, factor: float, step: int,
                 iterate: np.ndarray | None = None, advance: bool = False) -> ContactField:
        """The field with contact on the current crack faces (:class:`~decm_fast.contact.
        crack_faces.CrackFaceContact`); a piece no support holds is one the faces must."""
        st = self.state
        return self.contact.solve(st.contact, model, st.faces, u, factor, step, iterate,
                                  self._mechanism if st.pieces.free else None, st.twins,
                                  advance)

    def _pairs_only(self) -> bool:
        """Whether every solve is a pair solve (faces or twins hold it, or the control)."""
        st = self.state
        return bool(st.pieces.free) or st.twins is not None or self.contact.controlled

    def _mechanism(self, why: str, reason: Failure = Failure.UNRESTRAINED, history=None,
                   nodes: tuple = ()) -> LoosePiece:
        return self.state.pieces.mechanism(self.state.history, why, reason, history, nodes)

    # ------------------------------------------------------------------ check
    def check(self, model: Model, stress: np.ndarray) -> tuple[list[CheckedTip], Nucleus | None]:
        """The criterion at every growing tip under the triangle stresses ``stress``, and
        where the scan would start a crack (None: nowhere)."""
        st = self.state
        off = st.pieces.off
        if self.interfaces is not None:  # no crack starts within an increment of them
            gm = model.mesh
            near = self.interfaces.near(gm.points[gm.triangles].mean(axis=1))
            off = np.union1d(off, np.flatnonzero(near))
        return (self.criterion.check(model.mesh, st.cracks, stress),
                self.nucleation.find(model.mesh, st.cracks, stress, off))

    def _record_onset(self, k: int, factor: float, checks: list, nucleus: Nucleus | None,
                      stress: np.ndarray, u: np.ndarray) -> None:
        """Where and at which load factor this step's first change began (:class:`Onset`)."""
        st = self.state
        before, model = st.before, st.model
        onset = self._onset(model, factor, stress)
        tip = min(checks, key=lambda c: c.check.d) if checks else None
        if tip is not None and (nucleus is None or tip.check.d <= nucleus.d):
            kind, point = "tip", tip.branch.tip.copy()
        else:
            kind, point = "nucleation", nucleus.point.copy()
        f0 = before.factor
        # (under the opening control a step may end at the factor it started from)
        u_onset = u if factor == f0 else \
            before.u + (onset - f0) / (factor - f0) * (u - before.u)
        st.onsets.append(Onset(k, onset, u_onset, model, kind, point, model.tables()))

    def _onset(self, model: Model, factor: float, stress: np.ndarray) -> float:
        """Where between the last step's field and ``stress`` at ``factor`` (one mesh) the
        smallest d reaches 0. The model is linear between changes, so the stresses are
        interpolated, and the fraction found by bisection (no solve)."""
        f0, s0 = self.state.before.factor, self.state.before.stress
        ds = stress - s0  # once, not at each of the 33 fractions (the same values)

        def smallest(x: float) -> float:
            return _smallest(*self.check(model, np.ascontiguousarray(s0 + x * ds)))

        x = onset_fraction(smallest)
        return f0 if x is None else f0 + x * (factor - f0)

    # ------------------------------------------------------------------ change, remesh
    def change(self, k: int, n_inc: int, checks: list[CheckedTip],
               nucleus: Nucleus | None, interfaces: ContactStep | None = None) -> tuple:
        """One change in load step ``k`` (its increment ``n_inc`` + 1): grow the most
        critical tip (or, where it reaches an interface, stop it there or cross it, by the
        twin pairs ``interfaces`` of the last solve: :mod:`~decm_fast.fracture.interfaces`),
        or start a crack where the scan found one; the elements it reaches meshed again and
        the solver moved to the new model. Returns those elements."""
        st = self.state
        t0 = time.perf_counter()
        before = st.model
        best = min(checks, key=lambda c: c.check.d) if checks else None
        if best is not None and (nucleus is None or best.check.d <= nucleus.d):
            rule = self.interfaces
            hit = None if rule is None else rule.reaches(best)
            if hit is None or not rule.meet(best, rule.judge(
                    *hit, tractions(st.twins, interfaces, before.thickness,
                              st.contact.intact_joints(len(st.twins))), best.check.d), k):
                grow_tip(self.setup, st.cracks, best,
                         lambda q: self.criterion.material_at(before.mesh, q), k, st.history)
            crack, branch, chk = best.crack, best.index, best.check
            d, direction, kink = chk.d, chk.direction, chk.kink
        else:
            self.nucleation.start(before.mesh, st.cracks, nucleus, k)
            crack, branch = len(st.cracks.cracks) - 1, -1
            d, direction, kink = nucleus.d, nucleus.direction, 0.0
        changed = self.remesh(st.unsplit)
        if before.nonlinear:  # the elements not remeshed keep their secant state
            base = self.scene.material_table
            gone = set(changed)
            st.model.restore_tables(tuple(base if e in gone else before.table(e)
                                          for e in range(before.n_elements)))
        st.contact.meshed_again(changed)
        t1 = time.perf_counter()
        # the run's solver follows while the structure stands without its crack faces (a
        # piece no support holds makes it singular: the pairs' solver alone carries on)
        try:
            done = None if st.pieces.free or st.solver is None else \
                st.solver.remesh(st.model, changed)
        except SingularMatrixError as err:
            raise ConvergenceError(
                f"step {k}: after the increment the structure is not held ({err}); the "
                "cracks may have cut out a piece that nothing holds", st.history,
                Failure.UNRESTRAINED) from err
        st.times["remesh"] += time.perf_counter() - t0
        st.history.increments.append(Increment(
            k, crack, branch, d, direction, kink, changed,
            0 if done is None else done.factorizations, t1 - t0,
            0.0 if done is None else done.seconds))
        log.info("step %d, increment %d: crack %d branch %d, d = %.4g Pa, kink %.2f deg; %d "
                 "elements meshed again", k, n_inc + 1, crack, branch, d, math.degrees(kink),
                 len(changed))
        return changed

    def remesh(self, previous: GridMesh | None = None) -> tuple:
        """Mesh the cracks (keeping the unchanged elements of ``previous``), split the crack
        faces, build the model and find the pieces no support holds; returns the elements
        whose mesh changed."""
        st = self.state
        cm = crack_mesh(self.scene, st.cracks, previous)
        mesh, twins = split_twins(cm.mesh, self.scene) if self.scene.relaxed_sides() else \
            (cm.mesh, None)
        # the last model's element loads are kept where its mesh is the same (not with the
        # twins split: their numbering is the split mesh's)
        model = Model(self.scene, mesh, st.model if twins is None else None)
        self._along_sides(cm.unsplit)
        st.pieces.update(model, (len(st.cracks.cracks),
                                 sum(not b.active for b in st.cracks.branches)), twins)
        st.twins = twins
        if st.pieces.free and not len(cm.faces):
            if not self.setup.remove_loose or st.pieces.driven(model):
                raise self._mechanism("no support holds it")
            self._remove(model, "no support holds it", every=True)
        st.unsplit, st.model, st.faces = cm.unsplit, model, \
            cm.faces if twins is None else faces_across(cm.faces, twins)
        return cm.changed

    def _along_sides(self, unsplit: GridMesh) -> None:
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
                    "off the element sides", self.state.history)

    def _remove(self, model: Model, why: str, every: bool = False, near: tuple = ()) -> None:
        """The pieces nothing holds come off (:meth:`~.free_pieces.PieceState.remove`), and
        the run's solver moves to the model without them (the elements they lie in
        factorized again)."""
        st = self.state
        elements = st.pieces.remove(model, why, st.step, every, near)
        # the crack pairs' problem was condensed with those pieces free
        st.contact.forget()
        st.contact.meshed_again(elements)
        if self._pairs_only():  # the pairs' solver alone goes on
            return
        if st.solver is not None and st.solver.model is model:
            st.solver.remesh(model, tuple(sorted(elements)))
        else:  # the run's solver did not follow while the pieces stood on their faces
            st.solver = make_solver(model, self.options, comm=self.comm, progress=self.progress)


def tractions(twins, record: ContactStep | None, thickness: float,
              intact: np.ndarray | None = None):
    """The interfaces' twin pairs at the last solve, as the interface rule judges them
    (:class:`~decm_fast.fracture.interfaces.InterfaceTractions`); None without a record.
    ``intact``: the softening joints still at rest, bonded with their full strengths
    though elastic (a compliant joint is not tied)."""
    if twins is None or record is None or len(record.state) != len(twins):
        return None
    area = twins.length * thickness
    intact = np.zeros(len(twins), dtype=bool) if intact is None else intact
    return InterfaceTractions(
        twin_points(twins)[:, :2], twin_points(twins)[:, 2:],
        ((record.state == OPEN) | (record.state == SLIP)) & ~intact,
        (record.state == BONDED) | intact,
        record.normal_force / area, record.tangential_force / area, twins.tensile,
        twins.shear, twins.mohr_coulomb, twins.friction)


def _smallest(checks: list[CheckedTip], nucleus: Nucleus | None) -> float:
    """The smallest d of the tips and the nucleus (inf for none)."""
    return min([c.check.d for c in checks] + [nucleus.d if nucleus is not None else math.inf])


__all__ = ["CrackHistory", "CrackMesh", "CrackRun", "CrackStep", "CrackingAnalysis",
           "Increment", "Onset", "TipCheck", "crack_mesh", "tip_checks"]
