"""Discrete elements condensed onto their twin nodes, for the accelerated solvers.

Each element's DOFs are split into twin-node (interface) DOFs ``B``, shared with a
neighbour, and element-interior DOFs ``I`` (which include free domain-boundary DOFs).
Eliminating ``I`` gives the element's Schur complement ``S = K_BB - K_BI K_II^-1 K_IB``,
a dense matrix on its twin nodes. The twin-node problem ``sum_e S_e u_B = g`` is what the
paper's stabilisation solves iteratively; decm-fast solves it by conjugate gradients
(:func:`~.krylov.pcg`) on the operator of :mod:`.schur` with the BDDC preconditioner of
:mod:`.bddc`, whose coarse space (:mod:`.coarse_space`) is chosen here, once.

A :class:`Substructure` is the condensed elements: the twin-node interface
(:mod:`.interface`), the coarse space, the element types (:mod:`.element_types`: elements
with the same stiffness and the same DOF pattern share one factorization and one set of
dense operators, :mod:`.element_operators`; a periodic grid has at most 9 types) and their
packed layout (:mod:`.slots`). When the model changes some elements, only they get new
types (:meth:`Substructure.update`).

After a remesh (a new model, a new numbering) the substructure is built again, but only
the remeshed elements are factorized and condensed again: the twin-node index is read from
the mesh's element-ordered DOFs in whole-array operations, and the types of the other
elements are kept (and, by :mod:`.condensed_loads`, their condensed loads while their loads
stay the same).
"""

from __future__ import annotations

import logging
import time

import numpy as np

from ..model import Model
from ..model.model import SHARED_PRODUCTS
from .coarse_space import CoarseSpace, cracked_pieces, pattern_sizes, primal_nodes
from .element_operators import ElementTypeOperators, OperatorStore
from .element_types import ElementTypes
from .interface import TwinInterface, dof_roles, node_holders
from .parallel import SerialComm
from .slots import ElementSlots

log = logging.getLogger(__name__)


class Substructure:
    """The discrete elements of a model condensed onto its twin nodes.

    ``fixed`` is the Dirichlet pattern (default: the model's supports and driven DOFs). On
    several MPI ranks (``comm``) each rank works on its own block of elements; the
    numbering of the interface is global in any case. The coarse space is chosen once, when
    the object is built, and stays for its life: the primal DOFs and, with ``edges``, the
    edge averages (:class:`~.coarse_space.CoarseSpace`). ``reuse`` is the substructure of
    the model before a remesh, whose element types (and stiffnesses) this one takes over.

    ``interface`` is the twin-node interface, ``coarse`` the coarse space, ``types`` the
    element types in use (:class:`~.element_operators.ElementTypeOperators`), ``elements``
    this rank's elements in slot order with their types ``etype`` and global DOFs
    ``gdofs``, ``slots`` their packed layout; ``all_dofs`` every element's global DOFs in
    its local order, the elements one after the other from ``dof_start`` (the mesh's
    element-ordered DOFs), ``all_codes`` their roles (:mod:`.interface`). ``factorizations``
    counts the element factorizations computed, over remeshes too.
    """

    def __init__(self, model: Model, fixed: np.ndarray | None = None, comm=None,
                 reuse: Substructure | None = None, edges: bool = True):
        t0 = time.perf_counter()
        self.model = model
        if reuse is not None:
            model.reuse_stiffnesses(reuse.model)
        self.fixed = model.fixed if fixed is None else fixed
        self.comm = comm or SerialComm()
        gm = model.mesh
        count = node_holders(gm)
        twin = np.repeat(count >= 2, 2) & ~self.fixed
        self.interface = TwinInterface(gm, twin, self.comm)
        # the pieces of the cracked element meshes, kept over remeshes (of those still used)
        pieces = cracked_pieces(gm, None if reuse is None else reuse.coarse.pieces)
        primal = twin & np.repeat(primal_nodes(model, count >= 2, self.fixed, pieces), 2)
        # each element's DOF pattern, fixed for the life of the object: the role of every
        # global DOF, read at every element's DOFs at once; each element keeps views
        all_dofs = gm.all_element_dofs
        codes = dof_roles(twin, primal, self.fixed)[all_dofs]
        self.coarse = CoarseSpace(primal, codes, gm, count == 2 if edges else None, pieces)
        self.all_dofs, self.all_codes, self.dof_start = all_dofs, codes, gm.dof_start
        start = gm.dof_start.tolist()
        self._gdof, self._code, self._glob = {}, {}, {}
        for e in self.interface.mine.tolist():
            self._gdof[e] = all_dofs[start[e]:start[e + 1]]
            self._code[e] = codes[start[e]:start[e + 1]]
            self._glob[e] = self.coarse.edge_index[start[e]:start[e + 1]]
        # (element key, pattern) -> its operators, for the types in use; a remeshed model
        # keeps the types of its unchanged elements
        self._types = ElementTypes(self._type_key, None if reuse is None else reuse._types)
        # element factorizations computed (K_II of new types): cumulative
        self.factorizations = 0 if reuse is None else reuse.factorizations
        t1 = time.perf_counter()
        self._build_types(self.interface.mine)
        t2 = time.perf_counter()
        self._arrange()
        self.timings = {"classify": t1 - t0, "stiffness_and_factor": t2 - t1,
                        "pack": time.perf_counter() - t2}
        log.info("substructure (rank %d of %d): %d elements, %d types, %d twin-node DOFs, "
                 "%d coarse DOFs (%d of them edge averages)", self.comm.rank, self.comm.size,
                 len(self.elements), len(self.types), self.n_gamma, self.coarse.n_coarse,
                 self.coarse.n_edges)

    @property
    def n_gamma(self) -> int:
        """The number of twin-node DOFs (all ranks')."""
        return self.interface.n_gamma

    def _type_key(self, e: int) -> tuple:
        # same stiffness, same DOF pattern and same edges: same type
        return self.model.element_key(e), self._code[e].tobytes(), self._glob[e].tobytes()

    def _build_types(self, elements) -> int:
        """Build the types of ``elements`` not met before, in parallel threads (CHOLMOD and
        LAPACK release the GIL); returns how many factorizations that took."""
        gm = self.model.mesh
        # the largest first: it is the one the others wait for, so it starts at once
        reps = self._types.new(map(int, elements), order=lambda e: -gm.elements[e].n_nodes)
        if not reps:
            return 0
        # each thread assembles its own element's stiffness, which goes once condensed when
        # the elements are mostly distinct (the model's reactions are then matrix-free)
        keep = len(reps) * SHARED_PRODUCTS <= gm.n_elements

        # the operators' sizes are known from the DOF patterns: one store for the batch
        sizes = np.array([pattern_sizes(self._code[e], self._glob[e]) for e in reps],
                         dtype=np.int64).reshape(-1, 3)
        store = OperatorStore(sizes[:, 0], sizes[:, 1], sizes[:, 2])

        def build(k, e):
            r, c = divmod(e, gm.cols)
            Kl = self.model.element_stiffness_arrays(e, keep=keep)
            return ElementTypeOperators(Kl, self._code[e], self._glob[e], f"element [{r}, {c}]",
                                        store, k)

        built = self._types.build(reps, build)
        n = sum(t.factor is not None for t in built)
        self.factorizations += n
        return n

    def _arrange(self):
        """Number the types by first appearance, put elements of one type next to each other
        (their slots form one block, and a block is one matrix-matrix product) and pack."""
        mine = self.interface.mine
        etype = self._types.arrange(mine.tolist())
        self.types = self._types.types
        order = np.argsort(etype, kind="stable")
        self.elements = mine[order]
        self.etype = etype[order]
        self.gdofs = [self._gdof[int(e)] for e in self.elements]
        self.slots = ElementSlots(self.types, self.etype, self.elements, self.all_dofs,
                                  self.dof_start, self.interface, self.coarse)

    def update(self, elements) -> int:
        """The named elements changed in the model: give this rank's ones their new types
        (factorizing those not met before), and repack. Returns the factorizations computed;
        the preconditioner then needs building again."""
        mine = set(self._code)
        built = self._build_types([e for e in elements if int(e) in mine])
        self._arrange()
        return built

    def entries(self, ks, local: np.ndarray) -> np.ndarray:
        """Where the local DOFs ``local`` of elements ks (slot positions, of one type) sit
        in :attr:`all_dofs`: (len(ks), len(local)), for one gather of their DOFs or loads."""
        return self.dof_start[self.elements[ks]][:, None] + local[None, :]
