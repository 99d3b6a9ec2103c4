"""The methods that solve a model, behind one protocol (:class:`Solver`).

| method | class | what |
|---|---|---|
| ``decm`` | :class:`DecmSolver` | the paper's stabilisation cycles (Section 3.1) |
| ``decm-fast`` | :class:`DecmFastSolver` | the twin-node problem by BDDC-preconditioned CG |
| ``decm-direct`` | :class:`DecmDirectSolver` | the twin-node problem assembled and factorized |
| ``monolithic`` | :class:`MonolithicSolver` | the merged mesh factorized by CHOLMOD |
| ``dynamic-relaxation`` | :class:`DynamicRelaxationSolver` | a damped explicit run's steady state |
"""

from .factorization import BACKEND, factorize, factorize_any
from .fast import DecmDirectSolver, DecmFastSolver
from .history import DirectHistory, History
from .krylov import KrylovHistory, pcg
from .monolithic import MonolithicSolver
from .protocol import SOLVERS, Solver, Update, make_solver, register
from .relaxation import DynamicRelaxationSolver, RelaxationHistory
from .stabilisation import DecmSolver, RowStabilisation, StabilisationHistory, TwinData
from .substructure import Substructure

__all__ = [
    "BACKEND",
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
