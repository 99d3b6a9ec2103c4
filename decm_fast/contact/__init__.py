"""Contact at the twin nodes (Section 2.1): Mode I / Mode II detection, Coulomb friction,
debonding of cohesive interfaces.

- :mod:`.problem`: the structure condensed onto the twin pairs once, by any method;
- :mod:`.laws`: the pair states and the next change the laws call for;
- :mod:`.settle`: one load step, settled one change at a time (``align``) or all at once
  (``active-set``);
- :mod:`.ties` and :mod:`.pair_system`: the constrained pair problem and its bordered
  factorization for large interfaces.
"""

from .laws import BONDED, OPEN, SLIP, STATE_NAMES, STICK, ContactHistory, PairChange
from .problem import PairProblem, PairSolution
from .settle import (
    ContactStep,
    PairStates,
    Unrestrained,
    settle_active_set,
    settle_step,
    step_record,
)

__all__ = ["BONDED", "OPEN", "SLIP", "STATE_NAMES", "STICK", "ContactHistory", "ContactStep",
           "PairChange", "PairProblem", "PairSolution", "PairStates", "Unrestrained",
           "settle_active_set", "settle_step", "step_record"]
