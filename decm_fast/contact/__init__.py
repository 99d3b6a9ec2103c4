"""Contact at the twin nodes (Section 2.1): Mode I / Mode II detection, Coulomb friction,
debonding of cohesive interfaces.

- :mod:`.problem`: the structure condensed onto the twin pairs once, by any method;
- :mod:`.laws`: the pair states and the next change the laws call for;
- :mod:`.settle`: one load step, settled one change at a time (``align``) or all at once
  (``active-set``);
- :mod:`.newton`: one load step by a semismooth Newton method (``newton``), on a large
  interface from the sets of :mod:`.splitting` (ADMM);
- :mod:`.ties` and :mod:`.pair_system`: the constrained pair problem and its bordered
  factorization for large interfaces.
"""

from .laws import BONDED, OPEN, SLIP, STATE_NAMES, STICK, ContactHistory, PairChange
from .newton import coupled_solve, settle_newton
from .problem import PairProblem, PairSolution
from .settle import (
    ContactStep,
    PairStates,
    Unrestrained,
    settle_active_set,
    settle_step,
    step_record,
)

# [solver] contact: the settle of one load step
SETTLES = {"align": settle_step, "active-set": settle_active_set, "newton": settle_newton}

__all__ = ["BONDED", "OPEN", "SLIP", "STATE_NAMES", "STICK", "ContactHistory", "ContactStep",
           "PairChange", "PairProblem", "PairSolution", "PairStates", "Unrestrained",
           "SETTLES", "coupled_solve", "settle_active_set", "settle_newton", "settle_step",
           "step_record"]
