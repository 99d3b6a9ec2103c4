"""The methods that solve a model, behind one protocol (:class:`Solver`).

- ``decm`` (:class:`DecmSolver`): the paper's stabilisation cycles (Section 3.1);
- ``decm-fast`` (:class:`DecmFastSolver`): the twin-node problem by BDDC-preconditioned CG;
- ``decm-direct`` (:class:`DecmDirectSolver`): the twin-node problem assembled and
  factorized;
- ``monolithic`` (:class:`MonolithicSolver`): the merged mesh factorized by CHOLMOD;
- ``dynamic-relaxation`` (:class:`DynamicRelaxationSolver`): a damped explicit run's steady
  state.

The modules:

- :mod:`.protocol`: the :class:`Solver` protocol and the registry; :mod:`.history`: the
  records of a solve;
- :mod:`.stabilisation`: the paper's cycles, with their frame, element operator and
  records in :mod:`.sweep`; :mod:`.monolithic`; :mod:`.relaxation`;
- :mod:`.fast`: decm-fast, ``pcg`` (:mod:`.krylov`) on the twin-node operator of
  :mod:`.schur` with the BDDC preconditioner of :mod:`.bddc`, and decm-direct; both on a
  :mod:`.substructure`, the elements condensed onto their twin nodes: the
  :mod:`.interface`, the :mod:`.coarse_space`, the dense operators of each element type
  (:mod:`.element_operators`) and their packed layout (:mod:`.slots`); the condensed loads
  one solve leaves the next (:mod:`.condensed_loads`), and the field carried over a
  remesh (:mod:`.carry_over`);
- :mod:`.element_types`: the element-type cache of the condensed solvers (the sweeps' and
  the substructure's);
- :mod:`.factorization` and :mod:`.cholmod`: sparse Cholesky; :mod:`.parallel`: MPI;
  :mod:`.secant`: the secant iterations of effective laws.
"""

from .bddc import BDDC, CoarseSolve
from .factorization import BACKEND, factorize, factorize_any
from .fast import DecmDirectSolver, DecmFastSolver
from .history import DirectHistory, History
from .krylov import KrylovHistory, pcg
from .monolithic import MonolithicSolver
from .protocol import SOLVERS, Solver, Update, make_solver, register
from .relaxation import DynamicRelaxationSolver, RelaxationHistory
from .schur import SchurComplement
from .stabilisation import DecmSolver
from .substructure import Substructure
from .sweep import RowStabilisation, StabilisationHistory, TwinData

__all__ = [
    "BACKEND",
    "BDDC",
    "CoarseSolve",
    "SOLVERS",
    "DecmDirectSolver",
    "DecmFastSolver",
    "DecmSolver",
    "DirectHistory",
    "DynamicRelaxationSolver",
    "History",
    "KrylovHistory",
    "MonolithicSolver",
    "RelaxationHistory",
    "RowStabilisation",
    "SchurComplement",
    "Solver",
    "StabilisationHistory",
    "Substructure",
    "TwinData",
    "Update",
    "factorize",
    "factorize_any",
    "make_solver",
    "pcg",
    "register",
]
