"""Typed records of a cracking run: each change of the crack pattern (:class:`Increment`),
each load step's cracks (:class:`CrackStep`), the history of both, where a step's changes
began (:class:`Onset`), the field a step ends on (:class:`StepField`), the pieces that came
off (:class:`Removal`), the cohesive faces of each step (:class:`CohesiveStep`: the energy
dissipated per crack, the opening profile along each crack) and the run's cracks
(:class:`CrackRun`, ``Run.cracks``).

The cracks themselves (:class:`~decm_fast.fracture.cracks.Crack`, their branches) and the
criterion at a tip (:class:`~decm_fast.fracture.criterion.CheckedTip`) are the fracture
package's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..fracture.face_history import FaceStepRecord
from ..fracture.cracks import Crack
from ..mesh import Pairs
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


@dataclass(frozen=True)
class OpeningProfile:
    """The cohesive faces along one crack at the end of a load step, ordered by the
    distance ``s`` (m) from the crack's first point: normal opening ``w_n`` and slip ``w_t``
    (m), normal traction ``t_n`` (Pa, tension positive), and each pair's ``state``:
    ``"intact"`` (tied, never opened), ``"cohesive"`` (open and still carrying),
    ``"open"`` (past ``w_c``: traction-free) or ``"closed"`` (opened once, tied again)."""

    crack: int
    s: np.ndarray
    w_n: np.ndarray
    w_t: np.ndarray
    t_n: np.ndarray
    state: tuple

    @property
    def cohesive_length(self) -> float:
        """The length (m) of the cohesive zone: the span of the pairs still carrying."""
        on = np.array([x == "cohesive" for x in self.state], dtype=bool)
        return float(self.s[on].max() - self.s[on].min()) if on.sum() > 1 else 0.0


@dataclass(frozen=True)
class CohesiveStep:
    """The cohesive faces at the end of load step ``step``: the energy dissipated so far
    (J) in each crack (``per_crack``) and in all, each crack's opening profile, and the
    faces' record (``faces``: per pair, its position and state)."""

    step: int
    dissipated: float
    per_crack: tuple
    profiles: tuple
    faces: FaceStepRecord


def cohesive_steps(records: dict, cracks: list) -> list[CohesiveStep]:
    """One :class:`CohesiveStep` per load step from the faces' records ``records`` (by
    step), each pair given to the crack whose path passes nearest to it."""
    out = []
    for step in sorted(records):
        rec = records[step]
        which, along = nearest_crack(rec.points, cracks)
        states = rec.states()
        per, profiles = [], []
        for c in range(len(cracks)):
            mine = np.flatnonzero(which == c)
            order = mine[np.argsort(along[mine], kind="stable")]
            per.append(float(rec.dissipated[mine].sum()))
            profiles.append(OpeningProfile(c, along[order], rec.w_n[order], rec.w_t[order],
                                           rec.t_n[order], tuple(states[order])))
        out.append(CohesiveStep(step, float(rec.dissipated.sum()), tuple(per),
                                tuple(profiles), rec))
    return out


def nearest_crack(points: np.ndarray, cracks: list) -> tuple[np.ndarray, np.ndarray]:
    """For each point the crack whose path passes nearest, and where along it (m): from the
    seed's first point, positive towards its second and beyond, negative along a branch
    grown from the first. The paths are a few polylines: a loop over their segments."""
    n = len(points)
    best = np.full(n, np.inf)
    which = np.zeros(n, dtype=np.int64)
    along = np.zeros(n)
    for c, crack in enumerate(cracks):
        seed = np.asarray(crack.seed, dtype=float)
        length = float(np.hypot(*(seed[1] - seed[0])))
        for k, path in enumerate(crack.lines()):
            path = np.asarray(path, dtype=float)
            back = k > 0 and np.allclose(path[0], seed[0])
            start, sense = (0.0, -1.0) if back else ((length, 1.0) if k else (0.0, 1.0))
            run = 0.0
            for p, q in zip(path[:-1], path[1:]):
                seg = q - p
                L = float(np.hypot(*seg))
                if L == 0.0:
                    continue
                t = np.clip((points - p) @ seg / (L * L), 0.0, 1.0)
                d = np.hypot(*(points - (p + t[:, None] * seg)).T)
                closer = d < best
                best[closer], which[closer] = d[closer], c
                along[closer] = start + sense * (run + t[closer] * L)
                run += L
    return which, along


@dataclass
class CrackRun:
    """The cracks of a run: the crack records, the tip radius r, the increment length, the
    direction rule, every increment, the crack faces of the last mesh, the onset of every
    step that changed the cracks, (load control) the peak where the run ended, the
    pieces that came off (``loose_pieces = "remove"``), by load step, with cohesive
    faces each step's :class:`CohesiveStep`, and in a scene with contact or cohesive
    interfaces their twin pairs on the last mesh (``twins``; each step's ``interfaces``
    record holds them as that step's mesh had them)."""

    cracks: list[Crack]
    radius: float
    increment: float
    rule: str
    history: CrackHistory
    faces: CrackFaces | None = None
    onsets: list[Onset] = field(default_factory=list)
    peak: Onset | None = None  # load control: where the cracks started, and the run ended
    removals: list[Removal] = field(default_factory=list)
    cohesive: list[CohesiveStep] = field(default_factory=list)  # cohesive faces, per step
    twins: Pairs | None = None


__all__ = ["CohesiveStep", "CrackHistory", "CrackRun", "CrackStep", "Increment", "Onset",
           "OpeningProfile", "Removal", "StepField", "cohesive_steps", "nearest_crack"]
