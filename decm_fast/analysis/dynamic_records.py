"""The records of an explicit run (:mod:`.dynamics`): the energy history, the probes and
their readings, the frames kept, and the run itself."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.inertia import StableStep
from ..solvers import History


@dataclass
class DynamicHistory(History):
    """The energies of an explicit run, one entry per step ``n`` (arrays of the steps
    done): ``time`` (t_(n+1), s), ``kinetic`` (1/2 m v(n+1/2)^2), ``strain`` (1/2 u(n+1)' K
    u(n)), and the works up to then (J): ``external`` (loads), ``supports`` (what holds the
    held DOFs), ``damping`` (dissipated), ``contact`` (done by the pairs' impulses, negative
    where they dissipate); ``initial``: H before the first step; ``balance``: per step,
    ``H_n - initial - (external + supports + contact - damping)`` (J)."""

    time: np.ndarray = None
    kinetic: np.ndarray = None
    strain: np.ndarray = None
    external: np.ndarray = None
    supports: np.ndarray = None
    damping: np.ndarray = None
    contact: np.ndarray = None
    balance: np.ndarray = None
    initial: float = 0.0
    steps: int = 0
    stopped: str | None = None

    measure = "energy balance residual, of the largest energy term"

    @classmethod
    def sized(cls, n: int, tol: float) -> DynamicHistory:
        h = cls(method="explicit", tol=tol)
        for name in ("time", "kinetic", "strain", "external", "supports", "damping",
                     "contact", "balance"):
            setattr(h, name, np.zeros(n))
        return h

    def done(self) -> dict:
        """The arrays of the steps done."""
        k = self.steps
        return {name: getattr(self, name)[:k] for name in
                ("time", "kinetic", "strain", "external", "supports", "damping", "contact",
                 "balance")}

    @property
    def energy(self) -> np.ndarray:
        """``H_n``, kinetic plus strain, per step done."""
        k = self.steps
        return self.kinetic[:k] + self.strain[:k]

    @property
    def scale(self) -> float:
        """The largest energy term of the run (J)."""
        d = self.done()
        terms = [abs(self.initial)] + [float(np.abs(v).max(initial=0.0)) for name, v in
                                       d.items() if name not in ("time", "balance")]
        return max(terms)

    @property
    def final_gap(self) -> float:
        k = self.steps
        if not k:
            return 0.0
        return float(np.abs(self.balance[:k]).max()) / max(self.scale, 1e-300)

    @property
    def iterations(self) -> int:
        return self.steps

    def as_dict(self) -> dict:
        k = self.steps
        last = {name: float(v[-1]) for name, v in self.done().items()} if k else {}
        return {"method": self.method, "steps": k, "measure": self.measure,
                "balance_relative": self.final_gap, "initial_energy": self.initial,
                "last": last, "stopped": self.stopped}

    def report(self) -> list:
        if not self.steps:
            return [("steps", "0")]
        d = self.done()
        return [("steps", f"{self.steps:,}"),
                ("energy", f"kinetic {d['kinetic'][-1]:.6g} J, strain {d['strain'][-1]:.6g} J"
                           f" (initial {self.initial:.6g} J)"),
                ("works", f"external {d['external'][-1]:.6g} J, supports "
                          f"{d['supports'][-1]:.6g} J, damping {d['damping'][-1]:.6g} J, "
                          f"contact {d['contact'][-1]:.6g} J"),
                ("balance", f"{self.final_gap:.2e} of the largest term")]

    def failure_report(self) -> list:
        if not self.steps:
            return []
        k = self.steps
        return [f"  step {k}: t = {self.time[k - 1]:.6g} s, kinetic {self.kinetic[k - 1]:.6g} J,"
                f" strain {self.strain[k - 1]:.6g} J, initial {self.initial:.6g} J"]


@dataclass(frozen=True)
class ProbePoint:
    """Where a probe reads the mesh: its triangle, the barycentric weights of its three
    nodes, and its name."""

    name: str
    at: tuple
    triangle: int
    nodes: np.ndarray
    weights: np.ndarray


@dataclass
class ProbeRecord:
    """Every probe at every primal instant: ``time`` (n + 1,), ``displacement`` and
    ``velocity`` (n + 1, probes, 2; the velocity at t_n is the mean of the two dual ones
    around it), ``stress`` (n + 1, probes, 3: sxx, syy, sxy of the probe's triangle)."""

    probes: tuple
    time: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    stress: np.ndarray


@dataclass
class Frame:
    """The field at one primal instant: step, time, displacements and velocities (n_dofs,)."""

    step: int
    time: float
    u: np.ndarray
    v: np.ndarray


@dataclass
class DynamicRun:
    """What an explicit run did: its stable step, the energy history, the probes, the
    frames kept every ``output_every`` steps, the pairs' record (None without relaxed
    sides) and the timings (s)."""

    method: str
    stable: StableStep
    history: DynamicHistory
    probes: ProbeRecord
    frames: list
    output_every: int
    pairs: object = None
    timings: dict = field(default_factory=dict)
