"""The working state of a cracking run (:class:`CrackState`): everything the loop of Fig. 32
changes, in one record. A checkpoint saves it after every load step and a resumed run goes
on from it; the meshes, the model and the solvers are rebuilt from the cracks then
(meshing is content-addressed, so the rebuilt ones are those the run had).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..contact.crack_faces import FaceContactState
from ..contact.laws import ContactHistory
from ..fracture.cracks import CrackSet
from ..mesh import GridMesh, Pairs
from ..mesh.cracks import CrackFaces
from ..model import Model
from ..solvers import Solver
from .crack_records import CrackHistory, Onset, StepField
from .free_pieces import PieceState


@dataclass
class CrackState:
    """What a cracking run has reached: the cracks, their history and the onsets, the field
    the last load step ended on (``before``), the contact on the crack faces, the pieces
    the cracks cut out, the seconds spent remeshing and solving, the largest force a
    secant solve judged its residual by (the floor of the next one's) and the secant
    iterations made; the load step under way and (load control) the peak where the run
    ends; and, rebuilt from the cracks, the mesh before the crack faces are split
    (``unsplit``, which the next remesh keeps what it can of), the model, its crack faces,
    the run's solver (None while a piece stands on its crack faces only, or while the
    scene's contact or cohesive interfaces hold it: the pairs' solver carries the run then)
    and the twin pairs of those interfaces (None: the scene has none).

    A checkpoint keeps what the next load step starts from: neither the step under way
    nor the peak (a run ends at its peak), nor what is rebuilt."""

    cracks: CrackSet
    history: CrackHistory
    contact: FaceContactState
    pieces: PieceState = field(default_factory=PieceState)
    onsets: list[Onset] = field(default_factory=list)
    before: StepField | None = None
    times: dict = field(default_factory=lambda: {"remesh": 0.0, "solve": 0.0})
    secant_force: float = 0.0
    secant_iterations: int = 0
    step: int = 0
    peak: Onset | None = None
    unsplit: GridMesh | None = None
    model: Model | None = None
    faces: CrackFaces | None = None
    solver: Solver | None = None
    twins: Pairs | None = None

    @classmethod
    def start(cls, cracks: CrackSet, method: str, tol: float) -> CrackState:
        """The state before the first load step: the initial ``cracks``, the histories of a
        run by ``method`` with the contact tolerance ``tol``."""
        return cls(cracks, CrackHistory(method=method),
                   FaceContactState(ContactHistory(method="crack contact", tol=tol)))

    def __getstate__(self) -> dict:
        return {**self.__dict__, "step": 0, "peak": None, "unsplit": None, "model": None,
                "faces": None, "solver": None, "twins": None}


__all__ = ["CrackState"]
