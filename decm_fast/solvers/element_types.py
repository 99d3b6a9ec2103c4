"""The element types of the condensed solvers: one factorization and one set of operators
for every discrete element with the same stiffness and the same DOF pattern.

Both the paper's stabilisation (:mod:`.stabilisation`) and the substructured solvers
(:mod:`.substructure`) condense each element onto its sides. Elements with the same
stiffness key (mesh and material table, :meth:`~decm_fast.model.Model.element_key`) and the
same pattern of DOF roles give the same condensed operators, so those are built once per
*type*: a periodic grid has at most 9. The types of distinct keys are built in parallel
threads (CHOLMOD and LAPACK release the GIL). When the model changes some elements, only
their keys are looked up again, and only the keys not met before are built; a remeshed
model starts from the types of the model before, so its unchanged elements keep theirs.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable

import numpy as np

from ..threads import map_threads


class ElementTypes:
    """The objects built for each type key (a factorization, the dense operators of a
    type), shared by every item (an element, a sweep slot) with that key.

    ``key(item)`` is the item's type key. ``reuse`` starts from the types of another cache
    (that of the model before a remesh). :attr:`types` lists the types in use after
    :meth:`arrange`, in their order of first appearance.
    """

    def __init__(self, key: Callable[[int], Hashable], reuse: ElementTypes | None = None):
        self.key = key
        self._built: dict = {} if reuse is None else dict(reuse._built)
        self.types: list = []

    def __len__(self) -> int:
        return len(self._built)

    def __getitem__(self, key: Hashable):
        return self._built[key]

    def new(self, items: Iterable[int], order: Callable | None = None) -> list:
        """One item for each key among ``items`` not built yet (the first with that key),
        in their order of appearance, or sorted by ``order``."""
        first: dict = {}
        for item in items:
            k = self.key(item)
            if k not in self._built:
                first.setdefault(k, item)
        reps = list(first.values())
        return reps if order is None else sorted(reps, key=order)

    def build(self, reps: list, make: Callable, min_items: int = 2) -> list:
        """``make(k, reps[k])`` for each item of :meth:`new`, in parallel threads (from
        ``min_items`` items on), kept under its key; returns what was built, in the order
        of ``reps``. Each call must write only its own results."""
        built = map_threads(lambda k: make(k, reps[k]), range(len(reps)), min_items=min_items)
        self._built.update(zip((self.key(r) for r in reps), built))
        return built

    def arrange(self, items: Iterable[int]) -> np.ndarray:
        """Number the types of ``items`` by first appearance: ``types[etype[i]]`` is item
        i's (returned, int64). The types no item uses any more go."""
        index: dict = {}
        etype = [index.setdefault(self.key(i), len(index)) for i in items]
        self._built = {k: self._built[k] for k in index}
        self.types = list(self._built.values())
        return np.asarray(etype, dtype=np.int64)
