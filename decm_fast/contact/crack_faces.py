"""Contact on crack faces: the Section 2.1 laws on the node copies facing each other across a
crack (open, Mode I; closed with Coulomb friction, Mode II).

A crack face pair has the normal of its crack, not of an element side. The structure is
condensed onto the pairs' DOFs as for twin pairs (:class:`~.problem.PairProblem`), and the
condensed system turned into each pair's own frame (:mod:`.pair_frames`): for a copy with
crack normal n, the DOFs (x, y) become (normal, tangent) with the tangent ``(n_y, -n_x)``.
In that frame the ties and laws of the twin pairs apply unchanged (axis 0 is the normal,
copy b lies on the side n points to). Where three faces meet, every pair keeps its frame.
With contact or cohesive interfaces their twin pairs and the crack face pairs are one pair
problem, settled together (a twin pair's frame is x, y; :mod:`.pair_memory`).

:class:`CrackFaceContact` solves a field with that contact: only the pairs that close are
condensed and settled; what a solve leaves for the next is a :class:`FaceContactState`.
Cohesive faces (``[fracture] faces = "cohesive"``) carry the softening curve's tractions
while they open: every face pair is condensed, and each solve is the faces' settle from the
last load step's history (:class:`~decm_fast.fracture.face_history.FaceMemory`, carried to a
new mesh by position); beside softening joints, under the opening control, with ``G_F_II``
or Leon's strength, the joints' Newton settle's (:mod:`.face_joints`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import kernels as K
from ..errors import ConvergenceError, Failure, SingularMatrixError
from ..fracture.cohesive_faces import FaceHistory, FaceSettle, FaceSystem, FaceTrial
from ..fracture.leon import leon_a
from ..fracture.face_history import (
    FaceMemory,
    FaceStepRecord,
    face_step_record,
    match_points,
    notch_shares,
)
from ..mesh import Pairs
from ..mesh.cracks import CrackFaces
from ..model import Model
from ..scene import Scene, SolverOptions
from ..solvers import Solver
from . import SETTLES
from .face_joints import settle_beside_joints
from .opening import CrackControl
from .laws import OPEN, STICK, ContactHistory
from .pair_frames import (
    CrackFaceProblem,
    crack_frames,
    crack_pairs,
    join_pairs,
    junction_pairs,
    twin_frames,
)
from .pair_memory import (
    JointMemory,
    PairMemory,
    carry,
    joined,
    split,
    twin_points,
    twin_states,
)
from .settle import ContactStep, PairStates, Unrestrained, step_record
from .softening import FaceCohesion, Softening

COMPENETRATION = 1e-6  # crack-face overlap, relative to the largest displacement, let pass


@dataclass(frozen=True)
class ContactField:
    """A field with contact on the crack faces: the displacements, and the face pairs'
    record (None where no contact solve was needed: every face open); in a scene with
    contact or cohesive interfaces, their twin pairs' record (``interfaces``); under the
    opening control, the load factor the step found (``factor``, else None)."""

    u: np.ndarray | None
    contact: ContactStep | None
    interfaces: ContactStep | None = None
    factor: float | None = None


@dataclass
class FaceContactState:
    """What the contact on crack faces carries from one solve to the next: its history, the
    pairs' states at the last contact solve (``memory``); and, rebuilt after a resume
    (a checkpoint keeps only the first two), the pairs condensed (``problem``) with the
    model and pairs it was condensed for (``key``) and the element states it was condensed
    at, the pairs' solver, and the elements meshed again since the last condensation."""

    history: ContactHistory
    memory: PairMemory | None = None
    twins: PairMemory | None = None  # the interfaces' twin pairs at the last solve
    problem: CrackFaceProblem | None = None
    key: tuple | None = None
    condensed_at: list = field(default_factory=list)
    solver: Solver | None = None
    remeshed: tuple = ()
    # cohesive faces: the history the step started from (``committed``), the last solve's
    # (``trial``), their settles' iterations and each step's record
    committed: FaceMemory | None = None
    trial: FaceMemory | None = None
    face_history: FaceHistory | None = None
    face_steps: dict = field(default_factory=dict)
    # softening joints beside cohesive faces (:mod:`.face_joints`): the joints' history the
    # step started from and the last solve's
    joints: JointMemory | None = None
    joints_trial: JointMemory | None = None
    # the opening control's advance and direction from step to step ([steps] control)
    control: CrackControl | None = None

    def __getstate__(self) -> dict:
        return {**self.__dict__, "problem": None, "key": None, "condensed_at": [],
                "solver": None, "remeshed": ()}

    def start_step(self, step: int) -> FaceMemory | None:
        """The cohesive history a solve of load step ``step`` starts from: a trial of an
        earlier step is that step's converged end, committed now (the joints' beside the
        faces too)."""
        if self.trial is not None and self.trial.step < step:
            self.committed, self.trial = self.trial, None
        if self.joints_trial is not None and self.joints_trial.step < step:
            self.joints, self.joints_trial = self.joints_trial, None
        return self.committed

    def face_record_before(self, step: int) -> FaceStepRecord | None:
        """The cohesive faces' record of the last load step before ``step``, if any."""
        return self.face_steps.get(max((k for k in self.face_steps if k < step), default=-1))

    def intact_joints(self, n: int) -> np.ndarray:
        """Which of the ``n`` twin pairs of the last solve are softening joints still at
        rest (:class:`~.pair_memory.JointMemory`); none where no joint was settled."""
        last = self.joints_trial or self.joints
        if last is None or last.intact is None or len(last.intact) != n:
            return np.zeros(n, dtype=bool)
        return last.intact

    @property
    def corrected(self) -> bool:
        """Whether the condensation stands at an earlier secant state, the change a load."""
        return self.problem is not None and self.problem.correction is not None

    def meshed_again(self, elements) -> None:
        """The elements ``elements`` were meshed again (or changed) since the condensation."""
        self.remeshed = tuple(sorted(set(self.remeshed) | set(elements)))

    def forget(self) -> None:
        """The pieces the pairs were condensed with changed: nothing is kept of them."""
        self.problem, self.key, self.memory = None, None, None


# mechanism(why, reason, history, nodes): the error of a piece its crack faces must hold and
# do not (:class:`decm_fast.analysis.free_pieces.LoosePiece`)
Mechanism = Callable[..., Exception]


@dataclass(frozen=True)
class OwnFriction:
    """The initial cracks with a friction of their own: their segments' ends (k, 2) each,
    and their Coulomb coefficients (k,)."""

    start: np.ndarray
    end: np.ndarray
    friction: np.ndarray


class CrackFaceContact:
    """Fields with contact on the crack faces, by the solver options' ``contact`` settle;
    ``friction`` the crack friction, ``own`` that of the initial cracks with their own;
    ``tol`` the distance within which two points are the same (m)."""

    def __init__(self, options: SolverOptions, comm, friction: float, own: OwnFriction,
                 tol: float, cohesion: FaceCohesion | None = None,
                 notches: tuple = (np.zeros((0, 2)), np.zeros((0, 2)))):
        """``cohesion``: the cohesive faces' law (None: the faces are free); ``notches``:
        the segments (starts, ends) of the initial cracks whose faces are free in a
        cohesive run."""
        self.notches = notches
        self.options = options
        self.comm = comm
        self.friction = friction
        self.own = own
        self.tol = tol
        self.cohesion = cohesion
        self.junctions = True  # every pair of a junction (junction_pairs)
        # the interfaces have softening joints: every solve with twins is the joints' one
        self.joints = False
        # the opening control ([steps] control): every solve is the joints' one, with or
        # without interfaces, so that each step's jumps advance on one settle's history
        self.controlled = False

    @classmethod
    def of(cls, scene: Scene, options: SolverOptions, comm=None) -> CrackFaceContact:
        """The contact on the crack faces of ``scene``."""
        fr = scene.fracture
        own = [c for c in scene.cracks if c.friction is not None]
        cohesion = None
        if fr is not None and fr.cohesive:  # the scene's checks: one f_t and G_F
            m = next(m for m in scene.material_table if m.crackable)
            cohesion = FaceCohesion(Softening(fr.softening, m.f_t, m.G_F), fr.shear_weight,
                                    fr.G_F_II, leon_a(m.f_t, m.f_c) if fr.leon else None)
        # the initial cracks that are notches: cut through, their faces never cohesive
        notches = [c for c in scene.cracks if not c.cohesive]
        out = cls(options, comm, fr.crack_friction if fr is not None else 0.6, OwnFriction(
            np.array([c.start for c in own], dtype=float).reshape(-1, 2),
            np.array([c.end for c in own], dtype=float).reshape(-1, 2),
            np.array([c.friction for c in own], dtype=float)), 1e-9 * max(scene.grid.extent),
            cohesion, (np.array([c.start for c in notches], dtype=float).reshape(-1, 2),
                       np.array([c.end for c in notches], dtype=float).reshape(-1, 2)))
        out.junctions = junction_pairs(scene)
        out.joints = any(sp.softens for sp in scene.relaxed_sides().values())
        out.controlled = scene.steps.control is not None
        return out

    def solve(self, state: FaceContactState, model: Model, faces: CrackFaces,
              u: np.ndarray | None, factor: float, step: int,
              iterate: np.ndarray | None = None,
              mechanism: Mechanism | None = None, twins: Pairs | None = None,
              advance: bool = False) -> ContactField:
        """The field with contact on the crack faces (Section 2.1), and the pairs' record.

        While every face stays open the free solve ``u`` is the answer. Where faces would
        overlap, the structure is condensed onto those crack face pairs and the pairs
        settled one change at a time, as the twin pairs are: closed faces stick or slip by
        Coulomb (``crack_friction``), open ones carry nothing. Only the pairs that close are
        condensed (4 solves each): those closed at the last contact solve, those the free
        solve overlaps, and any the contact solve then overlaps, added until none does. A
        piece no support holds (``u`` is None) is held through all its pairs; while there
        is one, ``mechanism`` makes the error of faces that cannot hold it.

        ``iterate``: a secant iterate whose moduli the model now has; the pairs'
        condensation at an earlier state is then kept, and the state's change comes in as a
        load (:meth:`_settle`).

        ``twins``: the twin pairs of the scene's contact and cohesive interfaces. Every solve
        is then a pair solve (``u`` is None): the twin pairs and the crack face pairs that
        close, condensed together in one :class:`~.pair_frames.CrackFaceProblem` and
        settled by the same settle, each pair in its own frame.

        Under the opening control (``[steps] control``), with the faces' mode II energy
        given (``[fracture] G_F_II``) or Leon's strength, every solve is the joints' settle's
        (:mod:`.face_joints`), the twin pairs none where the scene has no interfaces, and
        the field carries the load factor found; ``advance``: the load step's first solve,
        which advances the pairs' jumps (the others hold that advance)."""
        if not len(faces) and twins is None:
            return ContactField(u, None)
        pairs, normals, kept = crack_pairs(faces, self.face_friction(faces), model.fixed,
                                           junctions=self.junctions)
        if twins is None and (self.controlled or (self.cohesion is not None and len(pairs)
                                                  and self.cohesion.by_joints)):
            twins = pairs.select(np.zeros(len(pairs), dtype=bool))
        if not len(pairs) and twins is None:
            if mechanism is not None:
                raise mechanism("no crack face pair touches it")
            return ContactField(u, None)
        if twins is not None and (self.cohesion is not None or self.joints):
            # cohesive faces beside any interface, free faces beside softening joints
            return ContactField(*settle_beside_joints(self, state, model, faces, pairs,
                                                      normals, kept, twins, factor, step,
                                                      iterate, mechanism, advance))
        if self.cohesion is not None:
            return self._cohesive(state, model, faces, pairs, normals, kept, factor, step,
                                  iterate, mechanism)
        if twins is not None:  # the pairs that closed before; more as the solves overlap
            managed = self._closed_before(state, pairs)
            gap = np.full(len(pairs), -1.0)
        elif u is None:
            managed = np.ones(len(pairs), dtype=bool)
            gap = np.full(len(pairs), -1.0)
        else:
            gap = faces.opening(u)[kept]
            managed = self._closed_before(state, pairs) | \
                (gap < -COMPENETRATION * displacement_scale(u))
        if not managed.any() and twins is None:
            return ContactField(u, None)
        for _ in range(len(pairs) + 1):  # each round adds a pair at least
            u_new, sol, ps, sub = self._settle(state, model, pairs, normals, managed, gap,
                                               factor, step, iterate, mechanism, twins)
            opening = faces.opening(u_new)[kept]
            more = ~managed & (opening < -COMPENETRATION * displacement_scale(u_new))
            if not more.any():
                break
            managed |= more
            gap = np.where(managed, np.minimum(gap, opening), gap)
        n_t = 0 if twins is None else len(twins)
        (ps_t, sol_t), (ps, sol) = split(ps, sol, n_t)
        state.memory = PairMemory(sub.points.copy(), ps)
        if twins is not None:
            state.twins = PairMemory(twin_points(twins), ps_t)
        return ContactField(u_new, _full_record(len(pairs), managed, ps, sol, opening, faces,
                                                kept, u_new),
                            None if twins is None else step_record(ps_t, sol_t))

    def notched(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which pairs lie on a notch, and the cohesive part of each pair's face
        (:func:`~decm_fast.fracture.face_history.notch_shares`)."""
        return notch_shares(points, *self.notches, self.tol)

    def intact(self, points: np.ndarray, step: int) -> FaceMemory:
        """The faces before any opening: intact, but on a notch cut through (past
        ``w_c`` for good: closed and sticking to start with, as the free faces' contact
        starts, and opened by the settle where in tension)."""
        mem = FaceMemory.intact(points, step)
        cut, _ = self.notched(points)
        mem.delta_max[cut] = np.inf
        mem.yielded[cut] = True
        return mem

    def face_friction(self, faces: CrackFaces) -> np.ndarray:
        """The Coulomb coefficient of each crack face pair: an initial crack's own
        ``friction`` on its segment, the crack friction elsewhere."""
        mu = np.full(len(faces.a), self.friction)
        own = self.own
        if len(own.friction) and len(mu):
            dist, which = K.nearest_segment(np.ascontiguousarray(faces.points), own.start,
                                            own.end)
            on = dist <= self.tol
            mu[on] = own.friction[which[on]]
        return mu

    def _closed_before(self, state: FaceContactState, pairs: Pairs) -> np.ndarray:
        """The pairs closed at the last contact solve (matched by position)."""
        if state.memory is None or not len(state.memory.points):
            return np.zeros(len(pairs), dtype=bool)
        j, same = match_points(pairs.points, state.memory.points, self.tol)
        return same & (state.memory.states.state[j] != OPEN)

    def _settle(self, state: FaceContactState, model: Model, pairs: Pairs, normals, managed,
                gap, factor: float, step: int, iterate, mechanism, twins: Pairs | None = None):
        """Condense and settle the managed pairs (after the ``twins``, where there are
        some); the field with them, the solution and states of them all, and the managed
        crack pairs' Pairs.

        Where a secant state changed elements since the pairs were condensed, they are
        condensed again; or, given the ``iterate`` whose moduli the model has, the
        condensation stays and the change comes in as the force ``(K_c - K) x``
        (:meth:`~decm_fast.contact.PairProblem.set_correction`): condensing costs a solve
        per pair DOF, four-fifths of a law prism's run when it was done every iteration."""
        sub = pairs.select(managed)
        every, frames = sub, crack_frames(normals[managed])
        ps = self._pair_states(state, sub, gap[managed])
        if twins is not None:
            every = join_pairs(twins, sub)
            frames = np.concatenate([twin_frames(len(twins)), frames])
            ps = joined(twin_states(state.twins, twins, self.tol), ps)
        prob = self.condensed(state, model, every, frames, managed, iterate, mechanism)
        opts = self.options
        try:
            sol, _ = SETTLES[opts.contact](prob, ps, step, factor, state.history, opts.tol,
                                           opts.max_cycles, model.thickness)
        except ConvergenceError as err:
            if mechanism is not None and err.reason is Failure.UNRESTRAINED:
                pair = err.pair if isinstance(err, Unrestrained) else -1
                nodes = (int(every.a[pair]), int(every.b[pair])) if pair >= 0 else ()
                raise mechanism("its crack faces open: they cannot hold it",
                                history=err.history, nodes=nodes) from err
            if mechanism is not None and err.reason in (Failure.MAX_CYCLES,
                                                        Failure.CHATTERING):
                raise mechanism("the contact on its crack faces does not settle (it slides "
                                "on): they do not hold it", err.reason, err.history) from err
            raise
        return pair_field(prob, model, sol.u, factor), sol, ps, sub

    def condensed(self, state: FaceContactState, model: Model, sub: Pairs, frames, managed,
                 iterate, mechanism) -> CrackFaceProblem:
        """The structure condensed onto the pairs ``sub`` (kept from the last solve where
        the model and the pairs are the same)."""
        key = (id(model), managed.tobytes())
        prob = state.problem if state.problem is not None and state.key == key else None
        # the last pairs' solver follows the model and the pairs now managed, keeping the
        # factorizations of the elements whose mesh and DOF pattern did not change
        remeshed = None if state.solver is None else (state.solver, state.remeshed)
        keys = [model.element_key(e) for e in range(model.n_elements)]
        try:
            if prob is None:
                prob = CrackFaceProblem(model, sub, frames, self.options, self.comm,
                                        remeshed)
                state.problem, state.key, state.remeshed = prob, key, ()
                state.condensed_at = keys
            elif keys != state.condensed_at and iterate is None:
                # a secant state changed some elements since: condensed at it again
                prob.update([e for e, (a, b) in enumerate(zip(keys, state.condensed_at))
                             if a != b])
                state.condensed_at = keys
            prob.set_correction(None if keys == state.condensed_at else
                                model.reactions(iterate, None, tables=prob.tables)
                                - model.reactions(iterate, None))
        except SingularMatrixError:
            if mechanism is not None:
                raise mechanism("its crack faces cannot hold it") from None
            raise
        state.solver = prob.solver
        return prob

    def _cohesive(self, state: FaceContactState, model: Model, faces: CrackFaces, pairs: Pairs,
                  normals, kept, factor: float, step: int, iterate, mechanism) -> ContactField:
        """The field with cohesive crack faces: every pair condensed and settled by
        :class:`~decm_fast.fracture.cohesive_faces.FaceSettle` from the last step's history;
        the pairs' record, and the step's :class:`FaceStepRecord` kept in ``state``."""
        law, beta = self.cohesion.law, self.cohesion.beta
        managed = np.ones(len(pairs), dtype=bool)
        prob = self.condensed(state, model, pairs, crack_frames(normals), managed, iterate,
                             mechanism)
        key = state.key
        start = self.face_start(state, pairs, step)
        if state.trial is not None and state.trial.u is not None and \
                np.array_equal(state.trial.points, pairs.points):
            tr = state.trial  # a solve again in this step on the same faces: its ties
            start = FaceMemory(start.points, start.delta_max, start.yielded, tr.tied,
                               np.where(tr.tied, tr.offset_t, start.offset_t), step, tr.u)
        S = prob.S.toarray() if prob.sparse else np.asarray(prob.S)
        system = FaceSystem(S, prob.r0(factor), prob.held, prob.held_values(factor), prob.an,
                            prob.at, prob.bn, prob.bt, prob.multipliers)
        area = self.face_area(pairs, model.thickness)
        settle = FaceSettle(law, beta, area, pairs.friction, self.options.tol,
                            max_changes=4 * len(pairs) + 20)
        try:
            trial = settle.settle(system, start.delta_max, start.yielded, start.tied,
                                  start.offset_t, start.u, step, state.face_history)
        except ConvergenceError as err:
            if mechanism is not None and err.reason is Failure.UNRESTRAINED:
                raise mechanism("its cohesive crack faces cannot hold it",
                                history=err.history) from err
            raise
        state.key = key
        state.trial = FaceMemory(pairs.points.copy(), trial.delta_max, trial.yielded,
                                 trial.tied, trial.offset_t, step, trial.u)
        u = pair_field(prob, model, trial.u, factor)
        state.face_steps[step] = face_step_record(step, pairs.points, trial, area,
                                                  self.cohesion)
        record = cohesive_record(len(faces), kept, trial, area, faces, u)
        return ContactField(u, record)

    def face_start(self, state: FaceContactState, pairs: Pairs, step: int) -> FaceMemory:
        """The cohesive history the faces ``pairs`` start load step ``step`` from: the last
        step's, carried to them by position; a new face intact (a notch's cut through)."""
        if state.face_history is None:
            state.face_history = FaceHistory("cohesive faces", self.options.tol)
        base = state.start_step(step)
        fresh = self.intact(pairs.points, step)
        return fresh if base is None else base.carried(pairs.points, self.tol, step, fresh)

    def face_area(self, pairs: Pairs, thickness: float) -> np.ndarray:
        """The cohesive area of each face pair (m^2): a pair where a crack grew from a
        notch's end has its face partly on the notch, which carries nothing."""
        area = pairs.length * thickness * self.notched(pairs.points)[1]
        return np.where(area > 0, area, pairs.length * thickness)

    def _pair_states(self, state: FaceContactState, pairs: Pairs,
                     gap: np.ndarray) -> PairStates:
        """The crack pairs' states to start from: those of the last contact solve where a
        pair is still there (same position), else closed where the open solve overlaps."""
        ps = PairStates.at_rest(pairs)
        ps.state[:] = np.where(gap < 0, STICK, OPEN)
        if state.memory is not None:
            carry(ps, state.memory, pairs.points, self.tol)
        return ps


def cohesive_record(n, kept, trial: FaceTrial, area, faces: CrackFaces, u) -> ContactStep:
    """Every crack face pair's record: the kept ones' states (tied: stick, else open) and
    forces (tension positive), the others open with their opening from the field."""
    out = ContactStep(state=np.full(n, OPEN), debonded=np.zeros(n, dtype=bool),
                      gap=faces.opening(u), slip=faces.sliding(u), normal_force=np.zeros(n),
                      tangential_force=np.zeros(n))
    out.state[kept] = np.where(trial.tied, STICK, OPEN)
    out.debonded[kept] = trial.yielded
    out.normal_force[kept] = trial.t_n * area
    out.tangential_force[kept] = trial.t_t * area
    return out


def pair_field(prob, model: Model, u_pairs: np.ndarray, factor: float) -> np.ndarray:
    """The whole field with the pair system's unknowns ``u_pairs`` held (a platen's last)."""
    return prob.solver.solve(prob.loads(factor), prob.prescribe(model.prescribed(factor),
                                                                u_pairs))


def displacement_scale(u: np.ndarray) -> float:
    """The largest displacement of ``u``, never below 1e-300 (what overlaps are judged by)."""
    return max(float(np.abs(u).max()), 1e-300)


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


__all__ = ["COMPENETRATION", "ContactField", "CrackFaceContact", "CrackFaceProblem",
           "FaceContactState", "OwnFriction", "PairMemory", "crack_pairs",
           "displacement_scale"]
