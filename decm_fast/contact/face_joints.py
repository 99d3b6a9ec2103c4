"""Cohesive crack faces beside any interface, and free faces beside softening joints: one
pair problem, settled by the joints' Newton method.

In a cracking run with cohesive faces (``[fracture] faces = "cohesive"``) beside interfaces
of any kind, or with free faces beside softening interfaces (Lourenco-Rots joints with
``G_F``, a masonry's ``brick_crack``), the interfaces' twin pairs and every crack face pair
are condensed together (:class:`~.pair_frames.CrackFaceProblem`, each pair in its own
frame: a twin pair's x, y, a face pair's normal and tangent) and settled by
:func:`~.joints.settle_joints` with one :class:`~.pair_laws.PairLaws`, the interfaces' laws
then the faces' (:mod:`.face_law`: the softening curve in Camacho and Ortiz's effective
opening, rigid until ``f_t``, secant unloading, penalty contact and Coulomb friction once
closed; a free face, a contact interface's pair and a brittle one past its strength take
the contact part alone, :data:`~.pair_laws.CONTACT`). A joint and a face meet where a crack
reaches an interface: both are pairs of the one system, so a crack that stops at a joint
loads it and the joint softens by its own law in the same Newton iterations.

Every solve of a load step starts from the history at the step's start (a crack grows
several increments within one step, each solved again): the faces' (:class:`~decm_fast.
fracture.face_history.FaceMemory`, carried to a new mesh by position) and the joints'
(:class:`~.pair_memory.JointMemory`, carried by side and position). A solve's history is
the step's trial, committed when the next step starts
(:meth:`~.crack_faces.FaceContactState.start_step`). The settle's step cuts run from the
factor the step started at.
"""

from __future__ import annotations

import logging

import numpy as np

from ..errors import ConvergenceError, Failure
from ..fracture.cohesive_faces import FaceTrial
from ..fracture.face_history import FaceMemory, face_step_record
from ..mesh import Pairs
from ..mesh.cracks import CrackFaces
from ..model import Model
from .joints import jump_operator, settle_joints
from .opening import Jumps
from .pair_frames import crack_frames, join_pairs, twin_frames
from .pair_laws import CONTACT, JOINT, PairLaws
from .pair_memory import JointMemory, PairMemory, joined, split, twin_points, twin_states
from .laws import OPEN, SLIP, STICK
from .settle import PairStates, step_record

log = logging.getLogger(__name__)


def settle_beside_joints(contact, state, model: Model, faces: CrackFaces, pairs: Pairs,
                         normals, kept, twins: Pairs, factor: float, step: int, iterate,
                         mechanism, advance: bool = False):
    """The field with the cohesive faces ``pairs`` and the softening twin pairs
    ``twins`` settled together (module docstring), by ``contact`` (a
    :class:`~.crack_faces.CrackFaceContact`) from ``state``'s history at the step's start.
    Under the opening control (``state.control``) the load factor is found: the step's
    first solve (``advance``) advances the pairs' jumps, a solve after a crack change holds
    that advance (:class:`~.opening.CrackControl`). Returns the field, the crack face
    pairs' record, the twin pairs' record and the load factor."""
    from .crack_faces import cohesive_record, pair_field  # the module that calls this one

    n_t = len(twins)
    every = join_pairs(twins, pairs)
    frames = np.concatenate([twin_frames(n_t), crack_frames(normals)])
    managed = np.ones(len(pairs), dtype=bool)
    prob = contact.condensed(state, model, every, frames, managed, iterate, mechanism)
    start = contact.face_start(state, pairs, step)  # commits the last step's trials
    area = contact.face_area(pairs, model.thickness)
    if contact.cohesion is None:  # free faces: contact pairs, cut through from the start
        law = None
        face_laws = PairLaws.uniform(len(pairs), CONTACT, area)
        face_laws.yielded[:] = True
    else:
        cohesion = contact.cohesion
        law = cohesion.law
        face_laws = PairLaws.faces(law, area, cohesion.beta, cohesion.G_F_II, cohesion.leon_a)
        face_laws.delta_max = start.delta_max.copy()
        face_laws.yielded = start.yielded.copy()
        if start.beta is not None:  # the weights the faces on Leon's parabola yielded with
            face_laws.beta = np.where(np.isfinite(start.beta), start.beta, cohesion.beta)
    face_laws.friction = np.asarray(pairs.friction, dtype=float).copy()
    face_laws.wp_t = start.offset_t.copy()
    joints = PairLaws.of_interfaces(model.scene, twins, model.thickness)  # at rest
    points = twin_points(twins)
    if state.joints is not None:
        joints.commit(state.joints.carried(points, contact.tol, joints.history()))
    laws = PairLaws.join(joints, face_laws)
    prob.laws = laws
    faces_at = PairStates.at_rest(pairs)
    # a face that yielded is closed (sticking) where the step started closed, else open: the
    # exact contact's first sets (face_contact.py)
    faces_at.state[start.yielded & ~start.tied] = OPEN
    ps = joined(twin_states(state.twins, twins, contact.tol), faces_at)
    ps.factor = 0.0 if state.joints is None else state.joints.factor
    last = state.joints_trial or state.joints
    if last is not None and last.u is not None and len(last.u) == prob.n:
        ps.u = last.u.copy()  # the last solve's unknowns, where the pairs are the same
    # the control advances the pairs that soften: the joints and the cohesive faces (a
    # notch's faces are cut through: their contact's penalty jumps are no measure); before
    # the first of them, the steps are the scene's own
    control = state.control
    controlled = np.concatenate([laws.kind[:n_t] == JOINT, np.isfinite(start.delta_max)
                                 if law is not None else np.zeros(len(pairs), dtype=bool)])
    if not controlled.any():
        control = None
    try:
        taken = None
        if control is not None:
            if not advance and state.joints_trial is not None:
                ps.factor = state.joints_trial.factor  # a hold starts where the last ended
            how = control.advance if advance else control.hold
            try:
                taken = how(prob, ps, step, state.history, contact.options.tol,
                            contact.options.max_cycles, points, pairs.points, contact.tol,
                            controlled, factor)
            except ConvergenceError as err:
                if advance or err.reason is not Failure.MAX_CYCLES:
                    raise
                # a hold whose Newton iterations cycle: the step's crack settles at the
                # factor its last solve found instead, as under the scene's own control
                # (which stops, naming the step, where that has no equilibrium)
                log.info("opening control: step %d: the hold did not converge; settled at "
                         "factor %.6g", step, factor)
        if taken is None:
            sol, _ = settle_joints(prob, ps, step, factor, state.history,
                                   contact.options.tol, contact.options.max_cycles,
                                   model.thickness)
        else:
            sol, factor = taken.solution, taken.factor
    except ConvergenceError as err:
        if mechanism is not None and err.reason is Failure.UNRESTRAINED:
            raise mechanism("its crack faces and joints cannot hold it",
                            history=err.history) from err
        raise
    after = laws.history()
    rest = np.ones(n_t, dtype=bool)
    for k, v in after.items():
        rest &= v[:n_t] == 0
    state.joints_trial = JointMemory(points, {k: v[:n_t] for k, v in after.items()},
                                     step, factor, ps.u.copy(),
                                     (laws.kind[:n_t] == JOINT) & rest)
    w = jump_operator(prob, np.ones(len(every), dtype=bool)) @ sol.u
    if state.control is not None:
        state.control.observe(Jumps(step, points, pairs.points.copy(),
                                    w * np.repeat(controlled, 2), w))
    w_n, w_t = w[2 * n_t::2], w[2 * n_t + 1::2]
    yielded, wp = after["yielded"][n_t:], after["wp_t"][n_t:]
    closed = (ps.state[n_t:] == STICK) | (ps.state[n_t:] == SLIP)
    tied = ~yielded | (w_n < 0) | closed  # intact, or closed again
    trial = FaceTrial(sol.u, w_n, w_t, -sol.lam_n[n_t:] / area, -sol.lam_t[n_t:] / area,
                      tied, wp, after["delta_max"][n_t:], yielded)
    leon = law is not None and contact.cohesion.leon_a is not None
    state.trial = FaceMemory(pairs.points.copy(), trial.delta_max, yielded, tied, wp, step,
                             beta=np.where(yielded, laws.beta[n_t:], np.nan) if leon else None)
    u = pair_field(prob, model, sol.u, factor)
    if law is not None:  # the cohesive faces' energy record
        state.face_steps[step] = face_step_record(step, pairs.points, trial, area,
                                                  contact.cohesion,
                                                  state.face_record_before(step), contact.tol)
    (ps_t, sol_t), _ = split(ps, sol, n_t)
    state.twins = PairMemory(points, ps_t)
    return u, cohesive_record(len(faces), kept, trial, area, faces, u), \
        step_record(ps_t, sol_t), factor


__all__ = ["settle_beside_joints"]
