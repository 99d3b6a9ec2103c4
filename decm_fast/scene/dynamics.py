"""The scene of an explicit dynamic run (Section 4 of the paper): ``[dynamics]``, the time
functions of loads (``time = {...}``) and ``[[probes]]``.

A scene with ``[dynamics]`` is integrated in time by central differences on the Cell
Method's time complex (:mod:`decm_fast.analysis.dynamics`); without it, loads have no
time function and probes are not read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .values import COORDINATE, MISSING_VALUE, SceneError, choice, flag, integer, number, vector

TIME = (1e-15, 1e9)  # s: durations, steps, instants
RATE = (0.0, 1e15)  # 1/s: frequencies, mass damping
DAMPING_TIME = (0.0, 1e3)  # s: stiffness damping
SPEED = (0.0, 1e8)  # m/s: initial velocity
DENSITY = (1e-6, 1e6)  # kg/m^3
MAX_TIME_STEPS = 10_000_000  # the default cap on a run's steps (its history: 64 B a step)

_TIME_KEYS = {
    "step": {"start"},
    "ramp": {"start", "rise"},
    "sine": {"start", "frequency", "phase"},
    "table": {"times", "values"},
}


@dataclass(frozen=True)
class TimeFunction:
    """The factor ``g(t)`` of a load (or of a prescribed displacement) in a dynamic run.

    ``step``: 0 before ``start``, 1 from it on. ``ramp``: 0 before ``start``, rising
    linearly to 1 over ``rise`` seconds, then 1. ``sine``: ``sin(2 pi frequency (t - start)
    + phase)`` from ``start`` on, 0 before. ``table``: piecewise linear through
    (``times``, ``values``), the first value before the first time and the last after.
    """

    kind: str
    start: float | None = None
    rise: float | None = None
    frequency: float | None = None
    phase: float | None = None
    times: tuple[float, ...] | None = None
    values: tuple[float, ...] | None = None

    def __post_init__(self):
        choice("kind", self.kind, tuple(_TIME_KEYS))
        used = _TIME_KEYS[self.kind]
        for name in ("start", "rise", "frequency", "phase", "times", "values"):
            v = getattr(self, name)
            if name not in used and v is not None:
                raise SceneError(name, v, f"is not used by kind = {self.kind!r}")
        if "start" in used:
            object.__setattr__(self, "start", 0.0 if self.start is None else
                               number("start", self.start, nonnegative=True, span=(0.0, 1e9),
                                      unit=" s"))
        if self.kind == "ramp":
            if self.rise is None:
                raise SceneError("rise", MISSING_VALUE, "is required for kind = 'ramp' (s)")
            object.__setattr__(self, "rise", number("rise", self.rise, positive=True,
                                                    span=TIME, unit=" s"))
        elif self.kind == "sine":
            if self.frequency is None:
                raise SceneError("frequency", MISSING_VALUE, "is required for kind = 'sine' "
                                 "(Hz)")
            object.__setattr__(self, "frequency", number("frequency", self.frequency,
                                                         positive=True, span=(1e-9, 1e15),
                                                         unit=" Hz"))
            object.__setattr__(self, "phase", 0.0 if self.phase is None else
                               number("phase", self.phase, span=(0.0, 1e3), unit=" rad"))
        elif self.kind == "table":
            for name in ("times", "values"):
                v = getattr(self, name)
                if v is None:
                    raise SceneError(name, MISSING_VALUE, "is required for kind = 'table'")
                if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) < 2:
                    raise SceneError(name, v, "must be a list of at least two numbers")
            t = tuple(number("times", x, nonnegative=True, span=(0.0, 1e9), unit=" s")
                      for x in self.times)
            if any(b <= a for a, b in zip(t, t[1:])):
                raise SceneError("times", list(t), "must increase")
            g = tuple(number("values", x, span=(0.0, 1e9)) for x in self.values)
            if len(g) != len(t):
                raise SceneError("values", list(g), f"must have one value per time "
                                 f"({len(t)} times)")
            object.__setattr__(self, "times", t)
            object.__setattr__(self, "values", g)

    def value(self, t: float) -> float:
        """``g(t)`` at one time (the explicit steps' call: no arrays)."""
        if self.kind == "table":
            return float(np.interp(t, self.times, self.values))
        if t < self.start:
            return 0.0
        if self.kind == "step":
            return 1.0
        if self.kind == "ramp":
            return min((t - self.start) / self.rise, 1.0)
        return math.sin(2 * math.pi * self.frequency * (t - self.start) + self.phase)

    def __call__(self, t):
        """``g(t)`` for a time or an array of times."""
        t = np.asarray(t, dtype=float)
        if self.kind == "table":
            return np.interp(t, self.times, self.values)
        after = t >= self.start
        if self.kind == "step":
            return np.where(after, 1.0, 0.0)
        if self.kind == "ramp":
            return np.clip((t - self.start) / self.rise, 0.0, 1.0)
        return np.where(after, np.sin(2 * np.pi * self.frequency * (t - self.start)
                                      + self.phase), 0.0)


@dataclass(frozen=True)
class Damping:
    """Rayleigh damping ``C = mass M + stiffness K``: ``mass`` (alpha, 1/s) and
    ``stiffness`` (beta, s). The damping ratio of a mode of angular frequency omega is
    ``alpha / (2 omega) + beta omega / 2``."""

    mass: float = 0.0
    stiffness: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "mass", number("mass", self.mass, nonnegative=True,
                                                span=RATE, unit=" 1/s"))
        object.__setattr__(self, "stiffness", number("stiffness", self.stiffness,
                                                     nonnegative=True, span=DAMPING_TIME,
                                                     unit=" s"))


@dataclass(frozen=True)
class Dynamics:
    """An explicit dynamic run over ``duration`` seconds.

    ``dt``: the time step (default 0.9 of the stable bound the elements give: see
    :func:`decm_fast.model.inertia.stable_step`); a ``dt`` above that bound is refused
    unless ``force = true``. ``output_every``: steps between the frames kept and written
    (VTU; default: at most 100 frames over the run; the probes record every step). The
    run takes whole steps up to the first instant at or past ``duration``. ``damping``: Rayleigh
    damping (``{ mass = alpha, stiffness = beta }``). ``velocity``: the initial velocity
    (m/s) of the nodes not held: ``[vx, vy]`` everywhere, or per material ``{ name = [vx,
    vy] }`` (a node between materials takes its triangles' momentum-weighted mean; the
    materials not named are at rest), or in Python a function ``f(x, y) -> (vx, vy)`` of
    the node arrays. ``max_steps``: a run that needs more steps is refused before any
    (default 10^7: the history keeps 64 bytes a step, and the probes 56 each).
    """

    duration: float
    dt: float | None = None
    output_every: int | None = None
    damping: Damping | None = None
    velocity: Any = None
    force: bool = False
    max_steps: int = MAX_TIME_STEPS

    def __post_init__(self):
        object.__setattr__(self, "duration", number("duration", self.duration, positive=True,
                                                    span=TIME, unit=" s"))
        object.__setattr__(self, "max_steps", integer("max_steps", self.max_steps,
                                                      positive=True))
        if self.dt is not None:
            dt = number("dt", self.dt, positive=True, span=TIME, unit=" s")
            if dt > self.duration:
                raise SceneError("dt", self.dt, f"is longer than the duration "
                                 f"{self.duration:g} s")
            if self.duration / dt > self.max_steps:
                raise SceneError("dt", self.dt, f"makes {self.duration / dt:.3g} steps, more "
                                 f"than max_steps = {self.max_steps:,}")
            object.__setattr__(self, "dt", dt)
        if self.output_every is not None:
            object.__setattr__(self, "output_every", integer("output_every",
                                                             self.output_every, positive=True))
        if self.damping is not None and not isinstance(self.damping, Damping):
            raise SceneError("damping", self.damping, "must be a Damping (in TOML an inline "
                             "table damping = { mass = ..., stiffness = ... })")
        v = self.velocity
        if isinstance(v, dict):
            if not v:
                raise SceneError("velocity", v, "a table of initial velocities must name at "
                                 "least one material: { name = [vx, vy] }")
            object.__setattr__(self, "velocity", {
                str(k): vector(f"velocity.{k}", x, span=SPEED, unit=" m/s")
                for k, x in v.items()})
        elif v is not None and not callable(v):
            object.__setattr__(self, "velocity", vector("velocity", v, span=SPEED,
                                                        unit=" m/s"))
        flag("force", self.force)


@dataclass(frozen=True)
class Probe:
    """A point whose displacement, velocity and stress a dynamic run records (``probes.csv``):
    ``at`` its global position, ``name`` its column prefix (default ``p0``, ``p1`` ...)."""

    at: tuple[float, float]
    name: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "at", vector("at", self.at, span=COORDINATE, unit=" m"))
        if self.name is not None and (not isinstance(self.name, str) or not self.name
                                      or not self.name.replace("_", "").isalnum()):
            raise SceneError("name", self.name, "must be a non-empty name of letters, digits "
                             "and underscores")
