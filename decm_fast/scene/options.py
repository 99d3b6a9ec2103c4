"""How a run is made: the plane model (``[analysis]``), the load steps (``[steps]``), the
solver (``[solver]``) and what it writes (``[output]``)."""

from __future__ import annotations

from dataclasses import dataclass

from .values import (
    LENGTH,
    METHODS,
    SceneError,
    choice,
    flag,
    integer,
    number,
)

__all__ = ["Analysis", "Control", "Output", "SolverOptions", "Steps"]

MAX_STEPS = 10_000


@dataclass(frozen=True)
class Analysis:
    """Plane model and out-of-plane thickness (m)."""

    type: str = "plane_stress"
    thickness: float = 1.0

    def __post_init__(self):
        choice("type", self.type, ("plane_stress", "plane_strain"))
        object.__setattr__(self, "thickness", number("thickness", self.thickness, positive=True,
                                                          span=LENGTH, unit=" m"))

    @property
    def plane_strain(self) -> bool:
        return self.type == "plane_strain"


CONTROL_KINDS = ("opening",)


@dataclass(frozen=True)
class Control:
    """An indirect control of the load steps (``[steps] control``), arc-length style: the
    load factor is an unknown of each step, and the step advances something the structure
    does instead. ``kind = "opening"``: the softening joints' jumps (openings and slips of
    every pair, one vector) advance by ``increment`` (m) along the direction of the last
    step's advance (Crisfield's linearised constraint, on the pairs' jumps); the first step
    advances them along their elastic growth with the load. A step that converges in a few
    Newton iterations doubles the next one's advance, up to ``max_increment`` (default
    ``increment``: constant steps); one that had to be cut keeps the cut advance. The curve
    is then followed
    through a snap-back (the load factor falls while the joints go on opening), where the
    scene's displacement control stops with a named error
    (:mod:`decm_fast.contact.opening`). In a cracking run with cohesive faces the jumps are
    those of the softening pairs (the cohesive faces and the joints; a notch's faces are
    no measure): until one of them can soften the steps are the scene's own, each step's
    solves after a crack change hold its advance, and the factor falls where a crack
    runs (:class:`~decm_fast.contact.opening.CrackControl`)."""

    kind: str
    increment: float
    max_increment: float | None = None

    def __post_init__(self):
        choice("kind", self.kind, CONTROL_KINDS)
        object.__setattr__(self, "increment", number("increment", self.increment,
                                                     positive=True, span=LENGTH, unit=" m"))
        if self.max_increment is not None:
            v = number("max_increment", self.max_increment, positive=True, span=LENGTH,
                       unit=" m")
            if v < self.increment:
                raise SceneError("max_increment", v, f"is below increment ({self.increment:g} "
                                 "m): the steps start at increment and grow to max_increment")
            object.__setattr__(self, "max_increment", v)


@dataclass(frozen=True)
class Steps:
    """Incremental loading: loads scaled 1/count, 2/count ... 1 (``constant`` ones in full),
    or at the given load ``factors``, increasing to 1 (finer steps where the response
    changes fast: before a peak). With ``factors``, ``count`` is their number.

    With ``control`` (a :class:`Control`) the load factor of each step is found, not given:
    the run takes at most ``count`` steps and ends at the full load (factor 1, the last step
    taken there by the scene's own control) or after ``count`` steps, wherever the curve
    then is."""

    count: int | None = None
    factors: tuple[float, ...] | None = None
    control: Control | None = None

    def __post_init__(self):
        if self.control is not None:
            if not isinstance(self.control, Control):
                raise SceneError("control", self.control, "must be a Control (in a scene "
                                 "file: control = { kind = \"opening\", increment = ... })")
            if self.factors is not None:
                raise SceneError("factors", list(self.factors), "are found by the control "
                                 "(control = {...}): give count, the most steps, instead")
        if self.factors is not None:
            f = self.factors
            if isinstance(f, (str, bytes)) or not hasattr(f, "__len__") or not len(f):
                raise SceneError("factors", f, "must be a non-empty list of load factors")
            f = tuple(number("factors", v, positive=True) for v in f)
            if any(b <= a for a, b in zip(f, f[1:])) or f[-1] != 1.0:
                raise SceneError("factors", list(f), "must increase step by step and end at "
                                 "1 (the full load)")
            if self.count is not None and self.count != len(f):
                raise SceneError("count", self.count, f"differs from the {len(f)} factors "
                                 "given; give one of them")
            object.__setattr__(self, "factors", f)
            object.__setattr__(self, "count", len(f))
        elif self.count is None:
            object.__setattr__(self, "count", 1)
        n = integer("count", self.count, positive=True)
        if n > MAX_STEPS:
            raise SceneError("count", n, f"is more than {MAX_STEPS:,} steps (each writes its own "
                             "VTU file; a finer ramp than that follows no load path better)")

    @property
    def load_factors(self) -> tuple[float, ...]:
        """The load factor of each step."""
        return self.factors if self.factors is not None else \
            tuple(k / self.count for k in range(1, self.count + 1))


# The coarse spaces of decm-fast's BDDC preconditioner.
COARSE_SPACES = ("edges", "vertices")
# How the secant iterations of effective laws solve each iteration's linear problem
# (decm_fast.solvers.secant).
SECANT_OPTIONS = ("refactorize", "initial", "frozen")
CONTACT_SETTLES = ("align", "active-set", "newton")

# Below this many DOFs ``decm run`` compares a decm solve with the monolithic one on the same
# mesh when the scene does not say (``[solver] check``): there the reference costs well under
# a second (the demo: 3,800 DOFs, 0.03 s). Above it the comparison would cost more than the
# solve it checks (at 32 x 32 elements the monolithic solve is slower than decm-fast's).
CHECK_DOFS = 50_000


@dataclass(frozen=True)
class SolverOptions:
    """How to solve: ``method`` ``"decm"`` (the paper's stabilisation), ``"decm-fast"`` (the
    same twin-node problem by BDDC-preconditioned conjugate gradients), ``"decm-direct"``
    (the condensed twin-node problem factorized) or ``"monolithic"`` (the reference).

    ``tol`` is the relative twin-node displacement gap that ends the outer (row-level)
    loop, ``inner_tol`` the one that ends each row stabilisation (default ``tol / 10``: the
    inner loops must be tighter than the outer one, or their residue becomes a floor the
    outer gap cannot get under). ``max_cycles`` bounds each loop. ``check = true`` also
    solves monolithically and reports the difference (only for the decm methods); unset, the
    library does not, and ``decm run`` does below :data:`CHECK_DOFS` DOFs. Every field is
    verified in any case, by its equilibrium residual. For
    ``decm-fast``, ``tol`` bounds the relative preconditioned residual and ``max_cycles`` the
    iterations, and ``coarse`` chooses its BDDC coarse space: ``"edges"`` (the default: the
    cross points, the twin nodes where stiff inclusions reach a side, and the average of each
    side's displacements) or ``"vertices"`` (the same without the side averages: more
    iterations, each a little cheaper).

    Materials with an effective law are solved by secant iterations
    (:mod:`decm_fast.solvers.secant`), at most ``max_secant`` per load step, to ``tol``;
    ``secant`` chooses how each solves its linear problem: ``"refactorize"`` (the default:
    the elements whose secant moduli changed are factorized again, through the solver's
    ``update``), ``"initial"`` (initial-stiffness iterations: every factorization is kept)
    or ``"frozen"`` (conjugate gradients on the secant operator, preconditioned by the
    factorized elastic model, refreshed when the iterations grow by half; not with
    ``decm``, which has no preconditioner to give).

    ``contact`` settles the contact pairs (twin pairs and crack faces): ``"align"`` (the
    default: the paper's one change at a time, Section 2.1) or ``"active-set"`` (every
    pair that violates a law changes at once, the slipping forces following the normal
    forces; one pair at a time again where that leaves a piece free or cycles:
    :func:`~decm_fast.contact.settle.settle_active_set`) or ``"newton"`` (a semismooth
    Newton method: every pair at once, each slipping force solved with its own normal
    force: :func:`~decm_fast.contact.newton.settle_newton`).
    """

    method: str = "decm"
    tol: float = 1e-8
    max_cycles: int = 1000
    check: bool | None = None
    inner_tol: float | None = None
    coarse: str = "edges"
    secant: str = "refactorize"
    max_secant: int = 200
    contact: str = "align"

    def __post_init__(self):
        choice("method", self.method, METHODS)
        choice("contact", self.contact, CONTACT_SETTLES)
        choice("coarse", self.coarse, COARSE_SPACES)
        choice("secant", self.secant, SECANT_OPTIONS)
        if self.secant == "frozen" and self.method == "decm":
            raise SceneError("secant", self.secant, "needs a method that gives a "
                             "preconditioner (decm-fast, decm-direct or monolithic); decm's "
                             "stabilisation cycles give none")
        object.__setattr__(self, "max_secant", integer("max_secant", self.max_secant,
                                                        positive=True))
        tol = number("tol", self.tol, positive=True)
        if tol >= 1.0:
            raise SceneError("tol", self.tol, "must be less than 1 (it is a relative gap)")
        object.__setattr__(self, "tol", tol)
        if self.inner_tol is not None:
            inner = number("inner_tol", self.inner_tol, positive=True)
            if inner > tol:
                raise SceneError("inner_tol", self.inner_tol, f"must not exceed tol = {tol:g}")
            object.__setattr__(self, "inner_tol", inner)
        object.__setattr__(self, "max_cycles", integer("max_cycles", self.max_cycles,
                                                        positive=True))
        if self.check is not None:
            flag("check", self.check)

    @property
    def inner_tolerance(self) -> float:
        """The row stabilisation tolerance: ``inner_tol``, or ``tol / 10``."""
        return self.inner_tol if self.inner_tol is not None else self.tol / 10


@dataclass(frozen=True)
class Output:
    """What a run writes. ``amplification`` is the displacement factor k of the deformed plot
    (0: chosen so that the largest displacement is 10% of the domain); ``levels`` the number
    of discrete colour ranges of the stress maps."""

    figures: bool = True
    vtu: bool = True
    amplification: float = 0.0
    levels: int = 10

    def __post_init__(self):
        for name in ("figures", "vtu"):
            flag(name, getattr(self, name))
        object.__setattr__(self, "amplification",
                           number("amplification", self.amplification, nonnegative=True))
        levels = integer("levels", self.levels, positive=True)
        if not 4 <= levels <= 64:
            raise SceneError("levels", self.levels, "must be between 4 and 64")
