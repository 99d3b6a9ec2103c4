"""Typed records of a cracking run: each change of the crack pattern (:class:`Increment`),
each load step's cracks (:class:`CrackStep`), the history of both, where a step's changes
began (:class:`Onset`), the field a step ends on (:class:`StepField`), the pieces that came
off (:class:`Removal`) and the run's cracks (:class:`CrackRun`, ``Run.cracks``).

The cracks themselves (:class:`~decm_fast.fracture.cracks.Crack`, their branches) and the
criterion at a tip (:class:`~decm_fast.fracture.criterion.CheckedTip`) are the fracture
package's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..fracture.cracks import Crack
from ..mesh.cracks import CrackFaces
from ..model import Model


@dataclass(frozen=True)
class Increment:
    """One change of the crack pattern: the load step, the crack and branch (-1: a
    nucleation), d before the change (Pa), the direction taken (rad), the kink from the
    tip's heading (rad), the elements meshed again, what the solver refactorized for them,
    and the seconds it took: meshing (and the new model), the solver's update, the solve
    after it and the criterion on the new field."""

    step: int
    crack: int
    branch: int
    d: float
    direction: float
    kink: float
    elements: tuple
    factorizations: int
    mesh_seconds: float
    update_seconds: float
    solve_seconds: float = 0.0
    check_seconds: float = 0.0

    @property
    def seconds(self) -> float:
        """The whole increment: mesh, update, solve and criterion."""
        return self.mesh_seconds + self.update_seconds + self.solve_seconds + \
            self.check_seconds


@dataclass(frozen=True)
class CrackStep:
    """The cracks at the end of a load step: increments made in it, growing tips, the
    smallest d left (Pa; inf without tips or crackable material), the elements updated."""

    increments: int
    tips: int
    smallest_d: float
    elements: tuple


@dataclass
class CrackHistory:
    """Every increment and every step of a cracking run (what an error carries)."""

    method: str
    increments: list[Increment] = field(default_factory=list)
    steps: list[CrackStep] = field(default_factory=list)

    def report(self) -> str:
        """Every increment, one line each."""
        return "\n".join(f"step {i.step}: crack {i.crack} branch {i.branch}, d = {i.d:.4g} Pa, "
                         f"kink {math.degrees(i.kink):.2f} deg, elements {list(i.elements)}"
                         for i in self.increments)

    def failure_report(self) -> list:
        """The last increments, as the CLI shows a failed run (the history protocol)."""
        lines = self.report().splitlines()[-6:]
        return ["  last increments:"] + [f"    {line}" for line in lines] if lines else []


@dataclass(frozen=True)
class Onset:
    """Where the crack pattern began to change in a load step: the load factor at which the
    smallest d reached 0 (between the previous step and this one, on the mesh then), the
    displacements there and that model, and the first change: ``"tip"`` (an existing tip
    grows) or ``"nucleation"``, at ``point``; ``tables`` the model's material state then
    (an effective law's secant state moves on after the onset)."""

    step: int
    factor: float
    u: np.ndarray
    model: Model
    kind: str = "tip"
    point: np.ndarray | None = None
    tables: tuple | None = None


@dataclass(frozen=True)
class StepField:
    """The field a load step ended on: its load factor, the triangle stresses and the
    displacements (where the next step's onset is looked for from)."""

    factor: float
    stress: np.ndarray
    u: np.ndarray


class Removal(NamedTuple):
    """The pieces that came off in a load step: the step, and where each lay."""

    step: int
    pieces: tuple


@dataclass
class CrackRun:
    """The cracks of a run: the crack records, the tip radius r, the increment length, the
    direction rule, every increment, the crack faces of the last mesh, the onset of every
    step that changed the cracks, (load control) the peak where the run ended, and the
    pieces that came off (``loose_pieces = "remove"``), by load step."""

    cracks: list[Crack]
    radius: float
    increment: float
    rule: str
    history: CrackHistory
    faces: CrackFaces | None = None
    onsets: list[Onset] = field(default_factory=list)
    peak: Onset | None = None  # load control: where the cracks started, and the run ended
    removals: list[Removal] = field(default_factory=list)


__all__ = ["CrackHistory", "CrackRun", "CrackStep", "Increment", "Onset", "Removal",
           "StepField"]
