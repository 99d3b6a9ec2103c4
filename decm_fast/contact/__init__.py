"""Contact at the twin nodes (Section 2.1): Mode I / Mode II detection, Coulomb friction,
debonding of cohesive interfaces.

- :mod:`.problem`: the structure condensed onto the twin pairs once, by any method;
- :mod:`.laws`: the pair states and the next change the laws call for;
- :mod:`.settle`: one load step, settled one change at a time (``align``) or all at once
  (``active-set``);
- :mod:`.newton`: one load step by a semismooth Newton method (``newton``), on a large
  interface from the sets of :mod:`.splitting` (ADMM);
- :mod:`.softening`, :mod:`.pair_laws` and :mod:`.joints`: softening curves, the law of
  every pair, and the Newton settle of softening pairs (Lourenco-Rots joints);
  :mod:`.opening`: the same pairs under an indirect control (the load factor found), in a
  cracking run with cohesive faces too (:class:`~.opening.CrackControl`);
- :mod:`.ties` and :mod:`.pair_system`: the constrained pair problem and its bordered
  factorization for large interfaces;
- :mod:`.pair_frames`: pairs condensed in frames of their own (crack faces, and crack faces
  with twin pairs), one frame per pair;
- :mod:`.crack_faces`: the contact on crack faces in a cracking run.
"""

from .joints import settle_joints
from .laws import BONDED, OPEN, SLIP, STATE_NAMES, STICK, ContactHistory, PairChange
from .newton import coupled_solve, settle_newton
from .opening import CrackControl, Jumps, OpeningStep, next_increment, settle_opening
from .pair_laws import PairLaws
from .problem import PairProblem, PairSolution
from .settle import (
    ContactStep,
    PairStates,
    Unrestrained,
    settle_active_set,
    settle_step,
    step_record,
)
from .softening import Softening


def softening_aware(settle):
    """``settle``, or the softening settle where the pair problem's laws soften
    (:mod:`.joints`): a scene without softening joints is settled as it always was."""
    def settle_pairs(prob, ps, step, factor, history, tol, max_cycles, thickness):
        if prob.laws is not None:
            return settle_joints(prob, ps, step, factor, history, tol, max_cycles, thickness)
        return settle(prob, ps, step, factor, history, tol, max_cycles, thickness)
    settle_pairs.__doc__ = settle.__doc__
    return settle_pairs


# [solver] contact: the settle of one load step
SETTLES = {"align": softening_aware(settle_step),
           "active-set": softening_aware(settle_active_set),
           "newton": softening_aware(settle_newton)}

__all__ = ["BONDED", "OPEN", "SLIP", "STATE_NAMES", "STICK", "ContactHistory", "ContactStep",
           "CrackControl", "Jumps",
           "PairChange", "PairLaws", "PairProblem", "PairSolution", "PairStates", "Unrestrained",
           "OpeningStep", "SETTLES", "Softening", "coupled_solve", "next_increment",
           "settle_active_set", "settle_joints",
           "settle_newton", "settle_opening", "settle_step", "step_record"]
