"""Scenes: what a DECM run models, as frozen dataclasses, built in Python or read from TOML.

Every check that can be made before meshing is made when a :class:`Scene` is built (see
:mod:`.checks`), so bad input fails before any work starts. Errors are :class:`SceneError`,
which names the offending key, as written in the TOML file, and its value.

Coordinates: element-level geometry (inclusions) uses the element's bottom-left corner as
origin; global positions (point loads, point supports) use the domain's bottom-left corner.
Row 0 is the top row, as in the paper.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from . import checks
from .dynamics import DENSITY, Damping, Dynamics, Probe, TimeFunction
from .geometry import interior_point, next_vertices, self_intersects, signed_area
from .values import (
    COORDINATE,
    DISPLACEMENT,
    EDGES,
    ENERGY,
    EXPANSION,
    FRICTION,
    LENGTH,
    LOAD,
    METHODS,
    MISSING_VALUE,
    MODULUS,
    TEMPERATURE,
    SceneError,
    choice,
    flag,
    indices,
    integer,
    number,
    positive_list,
    string,
    vector,
)

__all__ = ["Analysis", "Bond", "Crack", "Damping", "Dynamics", "ElementOverride", "Elements",
           "Fracture", "Grid", "Inclusion", "Interface", "Law", "Load", "Material",
           "MeshOptions", "Output", "Probe", "Scene", "SolverOptions", "Steps", "Support",
           "TimeFunction"]

MAX_ELEMENTS = 1_000_000
MAX_STEPS = 10_000
MAX_POLYGON = 5_000  # vertices of a polygon inclusion (its checks are quadratic)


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


@dataclass(frozen=True)
class Grid:
    """Rows and columns of rectangular discrete elements.

    Give either ``size`` (width, height of every element) or ``widths`` (columns, left to
    right) and ``heights`` (rows, top to bottom). After construction ``widths`` and
    ``heights`` are always set.
    """

    rows: int
    cols: int
    size: tuple[float, float] | None = None
    widths: tuple[float, ...] | None = None
    heights: tuple[float, ...] | None = None

    def __post_init__(self):
        rows = integer("rows", self.rows, positive=True)
        cols = integer("cols", self.cols, positive=True)
        for name, n in (("rows", rows), ("cols", cols)):
            if n > MAX_ELEMENTS:
                raise SceneError(name, n, f"is more than {MAX_ELEMENTS:,} elements")
        if rows * cols > MAX_ELEMENTS:
            name, n = ("rows", rows) if rows >= cols else ("cols", cols)  # the larger one
            raise SceneError(name, n, f"rows x cols = {rows * cols:,} elements is more than "
                             f"{MAX_ELEMENTS:,}")
        if self.size is not None:
            if self.widths is not None or self.heights is not None:
                raise SceneError("size", self.size, "give either size or widths/heights, not both")
            w, h = vector("size", self.size, positive=True, span=LENGTH, unit=" m")
            widths, heights = (w,) * cols, (h,) * rows
            size = (w, h)
        else:
            if self.widths is None or self.heights is None:
                missing = "widths" if self.widths is None else "heights"
                raise SceneError(missing, MISSING_VALUE, "give size, or both widths and heights")
            widths = positive_list("widths", self.widths, LENGTH, " m")
            heights = positive_list("heights", self.heights, LENGTH, " m")
            if len(widths) != cols:
                raise SceneError("widths", list(widths), f"must have cols = {cols} entries")
            if len(heights) != rows:
                raise SceneError("heights", list(heights), f"must have rows = {rows} entries")
            size = None
        for name, value in (("rows", rows), ("cols", cols), ("size", size),
                            ("widths", widths), ("heights", heights)):
            object.__setattr__(self, name, value)

    @property
    def n_elements(self) -> int:
        return self.rows * self.cols

    @property
    def extent(self) -> tuple[float, float]:
        """Width and height of the whole domain."""
        return float(sum(self.widths)), float(sum(self.heights))

    def x_lines(self) -> np.ndarray:
        """x of the vertical grid lines, left to right (cols + 1)."""
        return np.concatenate([[0.0], np.cumsum(self.widths)])

    def y_lines(self) -> np.ndarray:
        """y of the horizontal grid lines, top to bottom (rows + 1); the bottom is y = 0."""
        return float(sum(self.heights)) - np.concatenate([[0.0], np.cumsum(self.heights)])

    def origin(self, row: int, col: int) -> tuple[float, float]:
        """Global coordinates of the bottom-left corner of element (row, col)."""
        return float(self.x_lines()[col]), float(self.y_lines()[row + 1])


@dataclass(frozen=True)
class MeshOptions:
    """Target edge lengths (m) and the dual mesh.

    ``size`` applies in the matrix away from inclusions, ``inclusion_size`` along inclusion
    contours; in between the size grows linearly with the distance to the nearest contour,
    at rate ``grading``. ``min_angle`` (degrees) is Triangle's quality bound.
    """

    size: float
    inclusion_size: float | None = None
    dual: str = "barycentric"
    grading: float = 0.3
    min_angle: float = 30.0

    def __post_init__(self):
        size = number("size", self.size, positive=True, span=LENGTH, unit=" m")
        inc = size if self.inclusion_size is None else number(
            "inclusion_size", self.inclusion_size, positive=True, span=LENGTH, unit=" m")
        if inc > size:
            raise SceneError("inclusion_size", self.inclusion_size,
                             f"must not exceed size = {size} (it is the refined size)")
        choice("dual", self.dual, ("barycentric", "voronoi"))
        grading = number("grading", self.grading, positive=True)
        angle = number("min_angle", self.min_angle, positive=True)
        if angle > 34.0:
            raise SceneError("min_angle", self.min_angle,
                             "must be at most 34 degrees (Triangle may not terminate above)")
        for name, value in (("size", size), ("inclusion_size", inc), ("grading", grading),
                            ("min_angle", angle)):
            object.__setattr__(self, name, value)


def strengths(f_t, f_c, G_F, *, need_f_c: bool) -> tuple:
    """Validated ``(f_t, f_c, G_F)``: each given one positive; f_c and G_F need f_t, and
    f_t needs f_c when ``need_f_c`` (Leon's parabola)."""
    out = tuple(None if v is None else number(k, v, positive=True, span=span, unit=unit)
                for k, v, span, unit in (("f_t", f_t, MODULUS, " Pa"), ("f_c", f_c, MODULUS, " Pa"),
                                         ("G_F", G_F, ENERGY, " N/m")))
    if out[0] is None:
        for k, v in (("f_c", out[1]), ("G_F", out[2])):
            if v is not None:
                raise SceneError(k, v, "requires f_t (without a tensile strength nothing cracks)")
    elif need_f_c and out[1] is None:
        raise SceneError("f_t", out[0], "requires f_c: Leon's parabola is fitted to both "
                         "uniaxial circles (tension f_t and compression f_c)")
    return out


# The kinds of material law: linear elastic, or the paper's effective law (Section 2.3).
LAW_KINDS = ("linear", "effective")
MAX_LAW_POINTS = 10_000
STRAIN = (1e-12, 1.0)  # a compressive strain of a law (beyond 1 no continuum is left)
# how closely a law's first segment must follow E (its slope at the origin)
LAW_SLOPE_TOL = 1e-6


@dataclass(frozen=True)
class Law:
    """A material's uniaxial compression law: ``kind = "linear"`` (the default: linear
    elastic) or ``"effective"``, the paper's monotone effective law (Section 2.3).

    An effective law is a list of points ``(strain[i], stress[i])`` of compressive strain and
    effective stress, both positive numbers (Pa), from ``(0, 0)``; between them it is
    piecewise linear, beyond the last it goes on with the last segment's slope. Its first
    segment's slope is the material's ``E``. It must be strictly nondecreasing (the stress
    rises at every point) and its secant modulus ``stress / strain`` must not grow from one
    point to the next: the secant iterations converge for such laws (their stiffness never
    exceeds the one they start from), and every effective law identified from a compression
    test is one (``decm identify`` says where data is not).
    """

    kind: str = "linear"
    strain: tuple | None = None
    stress: tuple | None = None

    def __post_init__(self):
        choice("kind", self.kind, LAW_KINDS)
        if self.kind == "linear":
            for name in ("strain", "stress"):
                if getattr(self, name) is not None:
                    raise SceneError(name, getattr(self, name), "is not used by kind = 'linear'")
            return
        points = {}
        for name, span, unit in (("strain", STRAIN, ""), ("stress", MODULUS, " Pa")):
            value = getattr(self, name)
            if value is None:
                raise SceneError(name, MISSING_VALUE, "is required for kind = 'effective'")
            if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
                raise SceneError(name, value, "must be a list of numbers")
            if not 2 <= len(value) <= MAX_LAW_POINTS:
                raise SceneError(name, value, f"must hold 2 to {MAX_LAW_POINTS:,} points")
            out = [number(f"{name}[0]", value[0], lo=-1.0, hi=1.0) if name == "strain" else
                   number(f"{name}[0]", value[0], span=MODULUS, unit=unit)]
            out += [number(f"{name}[{i}]", v, positive=True, span=span, unit=unit)
                    for i, v in enumerate(value[1:], start=1)]
            if out[0] != 0.0:
                raise SceneError(f"{name}[0]", value[0], "must be 0: a law starts at (0, 0)")
            points[name] = tuple(out)
        eps, sig = points["strain"], points["stress"]
        if len(eps) != len(sig):
            raise SceneError("stress", list(sig), f"has {len(sig)} points, strain has "
                             f"{len(eps)}")
        for i in range(1, len(eps)):
            if not eps[i] > eps[i - 1]:
                raise SceneError(f"strain[{i}]", eps[i], f"must exceed strain[{i - 1}] = "
                                 f"{eps[i - 1]:g}: a law's strains increase")
            if not sig[i] > sig[i - 1]:
                raise SceneError(f"stress[{i}]", sig[i], f"is not above stress[{i - 1}] = "
                                 f"{sig[i - 1]:g} (at strain {eps[i]:g}): the law is not "
                                 "strictly nondecreasing there")
            if i > 1 and sig[i] * eps[i - 1] > sig[i - 1] * eps[i] * (1 + 1e-12):
                raise SceneError(f"stress[{i}]", sig[i], f"gives the secant modulus "
                                 f"{sig[i] / eps[i]:g} Pa at strain {eps[i]:g}, above "
                                 f"{sig[i - 1] / eps[i - 1]:g} Pa at strain {eps[i - 1]:g}: "
                                 "a law's secant modulus must not grow (the secant "
                                 "iterations would not converge)")
        object.__setattr__(self, "strain", eps)
        object.__setattr__(self, "stress", sig)

    @property
    def effective(self) -> bool:
        return self.kind == "effective"

    @property
    def slope(self) -> float:
        """The slope at the origin (the material's E)."""
        return self.stress[1] / self.strain[1]

    def __call__(self, strain) -> np.ndarray:
        """The stress (Pa) at compressive ``strain`` (array; 0 and below give 0 and the
        slope at the origin: the law is read in compression only)."""
        eps = np.asarray(strain, dtype=float)
        if not self.effective:
            raise ValueError("a linear law has no points: its stress is E times the strain")
        x, y = np.asarray(self.strain), np.asarray(self.stress)
        out = np.interp(eps, x, y)
        last = (y[-1] - y[-2]) / (x[-1] - x[-2])
        beyond = eps > x[-1]
        out[beyond] = y[-1] + last * (eps[beyond] - x[-1])
        below = eps < 0
        out[below] = self.slope * eps[below]
        return out


@dataclass(frozen=True)
class Material:
    """Linear elastic isotropic material, with optional strengths for crack propagation.

    ``E`` Young's modulus (Pa), ``nu`` Poisson's ratio, ``alpha`` thermal expansion (1/K).
    ``law`` (a :class:`Law`) makes it follow an effective law in compression; without it
    the material is linear. ``f_t`` and ``f_c`` are the uniaxial tensile and compressive
    strengths (Pa, both
    positive) that fit Leon's parabola ``tau^2 = a (f_t - sigma)``; ``G_F`` is the fracture
    energy (N/m), which sets the tip radius (see :meth:`Fracture.radius`). A material
    without ``f_t`` never cracks; ``f_t`` needs ``f_c``, and ``f_c`` and ``G_F`` need ``f_t``.
    ``rho`` is the density (kg/m^3), which a dynamic run (``[dynamics]``) needs.
    """

    E: float
    nu: float
    alpha: float = 0.0
    f_t: float | None = None
    f_c: float | None = None
    G_F: float | None = None
    law: Law | None = None
    rho: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "E", number("E", self.E, positive=True, span=MODULUS,
                                                  unit=" Pa"))
        if self.law is not None and not isinstance(self.law, Law):
            raise SceneError("law", self.law, "must be a Law (in TOML an inline table "
                             "law = { kind = \"effective\", strain = [...], stress = [...] })")
        if self.law is not None and self.law.effective and \
                abs(self.law.slope - self.E) > LAW_SLOPE_TOL * self.E:
            raise SceneError("law.stress[1]", self.law.stress[1],
                             f"makes the law's first slope {self.law.slope:.6g} Pa, not E = "
                             f"{self.E:.6g} Pa: an effective law starts at (0, 0) with slope E")
        object.__setattr__(self, "nu", number("nu", self.nu, lo=-1.0, hi=0.5))
        object.__setattr__(self, "alpha", number("alpha", self.alpha, span=EXPANSION,
                                                      unit=" 1/K"))
        for name, value in zip(("f_t", "f_c", "G_F"),
                               strengths(self.f_t, self.f_c, self.G_F, need_f_c=True)):
            object.__setattr__(self, name, value)
        if self.rho is not None:
            object.__setattr__(self, "rho", number("rho", self.rho, positive=True,
                                                   span=DENSITY, unit=" kg/m^3"))

    @property
    def crackable(self) -> bool:
        """Whether the material can crack (it has a tensile strength ``f_t``)."""
        return self.f_t is not None

    @property
    def nonlinear(self) -> bool:
        """Whether the material follows an effective law (a secant modulus per triangle)."""
        return self.law is not None and self.law.effective

    @property
    def characteristic_length(self) -> float | None:
        """Hillerborg's ``l_ch = E G_F / f_t^2`` (m), or ``None`` without ``f_t`` and ``G_F``."""
        if self.f_t is None or self.G_F is None:
            return None
        return self.E * self.G_F / self.f_t / self.f_t


@dataclass(frozen=True)
class Bond:
    """Strength of an inclusion's contour (the inclusion-matrix interface).

    ``f_t`` tensile strength (Pa, required), ``f_c`` compressive strength (Pa) and ``G_F``
    fracture energy (N/m), each positive when given. In TOML an inline table:
    ``bond = { f_t = 1.5e6, G_F = 40.0 }``.
    """

    f_t: float
    f_c: float | None = None
    G_F: float | None = None

    def __post_init__(self):
        if self.f_t is None:
            raise SceneError("f_t", MISSING_VALUE, "is required (the contour's tensile strength)")
        for name, value in zip(("f_t", "f_c", "G_F"),
                               strengths(self.f_t, self.f_c, self.G_F, need_f_c=False)):
            object.__setattr__(self, name, value)


DIRECTIONS = ("pole", "hoop")
VERTEX_STRESSES = ("triangle", "nodal", "split")
LOOSE_PIECES = ("stop", "remove")
CLEARANCE_SPAN = (0.5, 10.0)  # tip radii: below r a new crack would sit in a tip polygon
# Ratio g of the largest sigma_1 on a circle of radius r around a mode I tip to K / sqrt(2 pi r).
# The onset check is the same for both direction rules (the polygon's most critical Mohr
# circle, in pure tension the largest sigma_1), and that sigma_1 sits at theta = +-60 deg, where
# sigma_1 = K / sqrt(2 pi r) cos(theta/2) (1 + sin(theta/2)): g = 3 sqrt(3) / 4 = 1.299. A
# strength check f_t at radius r thus implies the toughness K = f_t sqrt(2 pi r) / g
# (shared/notes/cracks.md, section 3).
TIP_FACTOR = 3.0 * math.sqrt(3.0) / 4.0


@dataclass(frozen=True)
class Fracture:
    """Crack propagation (the ``[fracture]`` section). Without it nothing cracks.

    ``direction``: where a tip goes on the polygon of radius r around it, ``"pole"`` (from
    the Mohr pole to the tangency point of the critical circle: the paper's rule) or
    ``"hoop"`` (the largest hoop stress on the circle, a generalised MTS); both extend a tip
    when its most critical circle crosses Leon's domain. ``tip_radius`` (m): r; by
    default it follows from each material's fracture energy (:meth:`radius`). ``polygon``:
    number of sides of the tip polygon (6 to 72, default 12). ``increment`` (m): crack
    advance per growth, at most r (default r / 2, :meth:`step`). ``max_increments``: growths
    per load step (default 50). ``crack_friction``: Coulomb friction coefficient of closed
    crack faces (default 0.6). ``nucleation``: whether new cracks may start away from the
    existing ones (default true; false: only the ``[[cracks]]`` grow). ``vertex_stress``:
    the stress of the Mohr circle at each polygon vertex, ``"triangle"`` (the constant stress
    of the triangle holding it), ``"nodal"`` (interpolated from the nodal stresses of that
    triangle, each the area-weighted mean over the triangles of its material around the
    node, as the Cell Method's dual cells average it: the pole rule's direction then
    scatters four times less from mesh to mesh) or ``"split"`` (default: the triangle's for
    the onset, whose toughness g is derived for the stress at r, and the nodal one for the
    direction). ``clearance``: no crack starts within this many tip radii of an existing
    crack's ends (its tips and mouths), nor within half a tip radius of its lines (0.5 to
    10, default 3). ``loose_pieces``: what a piece the cracks cut out
    does when nothing holds it, neither a support nor its closed crack faces: ``"stop"``
    (default: the run raises, naming the piece) or ``"remove"`` (it comes off, as a spall
    does: its nodes are held where they started, so it carries nothing, and the run goes on).
    "Nothing holds it" is the contact settle's verdict, which changes one pair at a time and
    can give it for a piece that a later change would hold (one held by friction): a run
    with ``"remove"`` is then not verified.
    """

    direction: str = "pole"
    tip_radius: float | None = None
    polygon: int = 12
    increment: float | None = None
    max_increments: int = 50
    crack_friction: float = 0.6
    nucleation: bool = True
    vertex_stress: str = "split"
    clearance: float = 3.0
    loose_pieces: str = "stop"

    def __post_init__(self):
        choice("direction", self.direction, DIRECTIONS)
        choice("vertex_stress", self.vertex_stress, VERTEX_STRESSES)
        choice("loose_pieces", self.loose_pieces, LOOSE_PIECES)
        clearance = number("clearance", self.clearance, positive=True)
        if not CLEARANCE_SPAN[0] <= clearance <= CLEARANCE_SPAN[1]:
            raise SceneError("clearance", self.clearance, "must be between {:g} and {:g} tip "
                             "radii (closer, a new crack would start inside a tip's polygon)"
                             .format(*CLEARANCE_SPAN))
        object.__setattr__(self, "clearance", clearance)
        for name in ("tip_radius", "increment"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, number(name, getattr(self, name), positive=True,
                                                      span=LENGTH, unit=" m"))
        n = integer("polygon", self.polygon)
        if not 6 <= n <= 72:
            raise SceneError("polygon", self.polygon, "must be between 6 and 72 (sides of the "
                             "tip polygon)")
        object.__setattr__(self, "max_increments", integer("max_increments",
                                                            self.max_increments, positive=True))
        object.__setattr__(self, "crack_friction", number("crack_friction", self.crack_friction,
                                                           nonnegative=True, span=FRICTION))
        flag("nucleation", self.nucleation)

    @property
    def tip_factor(self) -> float:
        """g = 3 sqrt(3) / 4 = 1.299: the largest sigma_1 on the tip circle over K / sqrt(2 pi
        r), for both direction rules (they share the onset check)."""
        return TIP_FACTOR

    def radius(self, material: Material) -> float:
        """Tip radius r (m) in ``material``: ``tip_radius`` when given, else
        ``g^2 l_ch / (2 pi)`` with ``l_ch = E G_F / f_t^2``.

        That r makes the strength check at r imply the material's toughness:
        ``K = f_t sqrt(2 pi r) / g = sqrt(E G_F)``, independent of the mesh.
        """
        if self.tip_radius is not None:
            return self.tip_radius
        l_ch = material.characteristic_length
        if l_ch is None:
            raise SceneError("tip_radius", MISSING_VALUE, "give it, or f_t and G_F on the "
                             "material (r follows from l_ch = E G_F / f_t^2)")
        return self.tip_factor**2 * l_ch / (2.0 * math.pi)

    def step(self, r: float) -> float:
        """Crack advance (m) for tip radius ``r``: ``increment``, or ``r / 2``."""
        return self.increment if self.increment is not None else 0.5 * r


@dataclass(frozen=True)
class Crack:
    """An initial crack or notch (``[[cracks]]``): the segment from ``start`` to ``end``, in
    global coordinates [x, y] (m), origin at the domain's bottom-left corner. ``friction``:
    the Coulomb coefficient of its faces once closed, where it is not ``[fracture]
    crack_friction`` (an interface with a platen, say); what grows from its tips has the
    crack friction."""

    start: tuple[float, float]
    end: tuple[float, float]
    friction: float | None = None

    def __post_init__(self):
        for name in ("start", "end"):
            object.__setattr__(self, name, vector(name, getattr(self, name), span=COORDINATE,
                                                  unit=" m"))
        if self.friction is not None:
            object.__setattr__(self, "friction", number("friction", self.friction,
                                                        nonnegative=True, span=FRICTION))

    @property
    def length(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])


@dataclass(frozen=True)
class ElementOverride:
    """Give the elements in the selected ``rows`` and ``cols`` (default: all) another material."""

    material: str
    rows: tuple[int, ...] | None = None
    cols: tuple[int, ...] | None = None

    def __post_init__(self):
        string("material", self.material)
        for name in ("rows", "cols"):
            object.__setattr__(self, name, indices(name, getattr(self, name)))


@dataclass(frozen=True)
class Elements:
    """Default material of the discrete elements and per-element overrides (last one wins)."""

    material: str = "matrix"
    override: tuple[ElementOverride, ...] = ()

    def __post_init__(self):
        string("material", self.material)
        object.__setattr__(self, "override", tuple(self.override))


@dataclass(frozen=True)
class Inclusion:
    """A sub-domain of another material inside discrete elements, in element coordinates.

    ``shape``: ``"circle"`` (``center``, ``radius``), ``"ellipse"`` (``center``,
    ``semi_axes = [a, b]``, ``angle`` in degrees) or ``"polygon"`` (``vertices``).
    ``material = "void"`` makes a hole. ``elements``: ``"all"`` or a list of [row, col].
    ``bond``: the strength of the contour, a :class:`Bond` (not on a hole).
    """

    shape: str
    material: str
    center: tuple[float, float] | None = None
    radius: float | None = None
    semi_axes: tuple[float, float] | None = None
    angle: float = 0.0
    vertices: tuple[tuple[float, float], ...] | None = None
    elements: Any = "all"
    bond: Bond | None = None

    def __post_init__(self):
        choice("shape", self.shape, ("circle", "ellipse", "polygon"))
        string("material", self.material)
        if self.bond is not None and not isinstance(self.bond, Bond):
            raise SceneError("bond", self.bond, "must be a Bond (in TOML an inline table "
                             "bond = { f_t = ... })")
        allowed = {"circle": {"center", "radius"}, "ellipse": {"center", "semi_axes", "angle"},
                   "polygon": {"vertices"}}[self.shape]
        for name in ("center", "radius", "semi_axes", "vertices"):
            if getattr(self, name) is not None and name not in allowed:
                raise SceneError(name, getattr(self, name),
                                 f"is not used by shape = {self.shape!r}")
        if self.angle != 0.0 and "angle" not in allowed:
            raise SceneError("angle", self.angle, f"is not used by shape = {self.shape!r}")
        if self.shape in ("circle", "ellipse"):
            if self.center is None:
                raise SceneError("center", MISSING_VALUE, f"is required for shape = {self.shape!r}")
            object.__setattr__(self, "center", vector("center", self.center, span=COORDINATE,
                                                      unit=" m"))
        if self.shape == "circle":
            if self.radius is None:
                raise SceneError("radius", MISSING_VALUE, "is required for shape = 'circle'")
            object.__setattr__(self, "radius", number("radius", self.radius, positive=True,
                                                          span=LENGTH, unit=" m"))
        elif self.shape == "ellipse":
            if self.semi_axes is None:
                raise SceneError("semi_axes", MISSING_VALUE, "is required for shape = 'ellipse'")
            object.__setattr__(self, "semi_axes",
                               vector("semi_axes", self.semi_axes, positive=True,
                                      span=LENGTH, unit=" m"))
            object.__setattr__(self, "angle", number("angle", self.angle))
        else:
            v = self.vertices
            if v is None:
                raise SceneError("vertices", MISSING_VALUE, "is required for shape = 'polygon'")
            if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) < 3:
                raise SceneError("vertices", v, "must be a list of at least 3 [x, y] points")
            if len(v) > MAX_POLYGON:
                raise SceneError("vertices", f"<{len(v):,} points>", f"has more than "
                                 f"{MAX_POLYGON:,} vertices; give a coarser outline (the mesh "
                                 "follows inclusion_size along it in any case)")
            pts = tuple(vector("vertices", p, span=COORDINATE, unit=" m") for p in v)
            arr = np.asarray(pts)
            ext = float(np.ptp(arr, axis=0).max())
            for a in range(len(arr)):
                close = np.flatnonzero(np.abs(arr[a + 1:] - arr[a]).max(axis=1) <= 1e-12 * ext)
                if len(close):
                    raise SceneError("vertices", pts, f"vertex {list(pts[a])} is repeated "
                                     f"(positions {a} and {a + 1 + int(close[0])})")
            if self_intersects(arr, overlaps=False):
                raise SceneError("vertices", pts, "polygon intersects itself")
            if abs(signed_area(arr)) <= 1e-12 * ext**2:
                raise SceneError("vertices", pts, "polygon has zero area")
            if self_intersects(arr):
                raise SceneError("vertices", pts, "polygon intersects itself (two of its edges "
                                 "overlap along a line)")
            object.__setattr__(self, "vertices", pts)
        e = self.elements
        if isinstance(e, str):
            if e != "all":
                raise SceneError("elements", e, "must be 'all' or a list of [row, col]")
        else:
            if not hasattr(e, "__len__") or len(e) == 0:
                raise SceneError("elements", e, "must be 'all' or a non-empty list of [row, col]")
            pairs = []
            for p in e:
                if isinstance(p, (str, bytes)) or not hasattr(p, "__len__") or len(p) != 2:
                    raise SceneError("elements", e, "must be 'all' or a list of [row, col]")
                try:
                    pairs.append((integer("elements", p[0]), integer("elements", p[1])))
                except SceneError:
                    raise SceneError("elements", p, "each entry must be [row, col] with "
                                     "integer indices") from None
            object.__setattr__(self, "elements", tuple(pairs))

    def applies_to(self, row: int, col: int) -> bool:
        return self.elements == "all" or (row, col) in self.elements

    def perimeter(self) -> float:
        """Length of the contour (Ramanujan's approximation for ellipses; exact for circles)."""
        if self.shape == "polygon":
            p = np.asarray(self.vertices, dtype=float)
            return float(np.linalg.norm(next_vertices(p) - p, axis=1).sum())
        a, b = (self.radius, self.radius) if self.shape == "circle" else self.semi_axes
        h = ((a - b) / (a + b)) ** 2
        return math.pi * (a + b) * (1 + 3 * h / (10 + math.sqrt(4 - 3 * h)))

    def contour(self, target: float) -> np.ndarray:
        """Counter-clockwise polygon (n, 2) approximating the contour with edges of ``target``.

        Circles and ellipses start at angle 0 with a multiple of 4 vertices, so a contour
        tangent to an element side touches it at a vertex.
        """
        if self.shape == "polygon":
            pts = np.asarray(self.vertices, dtype=float)
            if signed_area(pts) < 0:
                pts = pts[::-1]
            out = []
            for a, b in zip(pts, next_vertices(pts)):
                n = max(1, int(math.ceil(np.linalg.norm(b - a) / target - 1e-9)))
                s = np.arange(n)[:, None] / n
                out.append(a + s * (b - a))
            return np.concatenate(out)
        a, b = (self.radius, self.radius) if self.shape == "circle" else self.semi_axes
        n = max(16, 4 * int(math.ceil(self.perimeter() / target / 4 - 1e-9)))
        t = 2 * math.pi * np.arange(n) / n
        cos_t, sin_t = np.cos(t), np.sin(t)
        # exact values at the quarter points, so that tangency with a side is exact
        q = np.arange(0, n, n // 4)
        cos_t[q], sin_t[q] = [1.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, -1.0]
        x, y = a * cos_t, b * sin_t
        phi = math.radians(self.angle)
        c, s = math.cos(phi), math.sin(phi)
        cx, cy = self.center
        if self.angle % 90.0 == 0.0:
            c, s = round(c), round(s)
        return np.column_stack([cx + c * x - s * y, cy + s * x + c * y])

    def inner_point(self, contour: np.ndarray) -> np.ndarray:
        """A point strictly inside the inclusion: the centre of a circle or ellipse, else a
        point inside its ``contour``."""
        return np.asarray(self.center, dtype=float) if self.center is not None \
            else interior_point(contour)

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact bounding box of the shape (element coordinates)."""
        if self.shape == "polygon":
            v = np.asarray(self.vertices)
            return v.min(axis=0), v.max(axis=0)
        c = np.asarray(self.center)
        if self.shape == "circle":
            return c - self.radius, c + self.radius
        a, b = self.semi_axes
        phi = math.radians(self.angle)
        half = np.array([math.hypot(a * math.cos(phi), b * math.sin(phi)),
                         math.hypot(a * math.sin(phi), b * math.cos(phi))])
        return c - half, c + half

    def extent(self) -> float:
        """The smallest width of the shape (its diameter for a circle)."""
        if self.shape == "circle":
            return 2 * self.radius
        if self.shape == "ellipse":
            return 2 * min(self.semi_axes)
        return float(np.ptp(np.asarray(self.vertices), axis=0).max())

    def summary(self) -> dict:
        """The keys that define the shape, for error messages."""
        return {k: getattr(self, k) for k in ("shape", "center", "radius", "semi_axes",
                                               "vertices") if getattr(self, k) is not None}


@dataclass(frozen=True)
class Support:
    """Fixed displacement components on a whole domain ``edge`` or at one ``point``."""

    fix: tuple[str, ...] = ("x", "y")
    edge: str | None = None
    point: tuple[float, float] | None = None

    def __post_init__(self):
        if (self.edge is None) == (self.point is None):
            raise SceneError("edge", self.edge, "give exactly one of edge or point")
        if self.edge is not None:
            choice("edge", self.edge, EDGES)
        else:
            object.__setattr__(self, "point", vector("point", self.point, span=COORDINATE,
                                                    unit=" m"))
        fix = self.fix
        if isinstance(fix, str) or not hasattr(fix, "__len__") or len(fix) == 0:
            raise SceneError("fix", fix, "must be a non-empty list of 'x' and/or 'y'")
        if any(c not in ("x", "y") for c in fix) or len(set(fix)) != len(fix):
            raise SceneError("fix", list(fix), "must list 'x' and/or 'y', each at most once")
        object.__setattr__(self, "fix", tuple(fix))

    @property
    def components(self) -> tuple[int, ...]:
        return tuple(0 if c == "x" else 1 for c in self.fix)


_LOAD_KEYS = {
    "point": {"at", "force"},
    "traction": {"edge", "value"},
    "body": {"value"},
    "temperature": {"delta"},
    "displacement": {"edge", "value"},
    "platen": {"edge", "value"},
}


@dataclass(frozen=True)
class Load:
    """One load: ``point`` force (N) ``at`` a global position, uniform ``traction`` (Pa) on an
    ``edge``, ``body`` force (N/m^3), uniform ``temperature`` change ``delta`` (K), or an
    imposed ``displacement`` (m) of a domain ``edge`` (displacement control), or a
    ``platen`` on an ``edge``.

    A platen is a loading plate or a stiff beam held from rotating: in each component its
    ``value`` table names (``{y = -29.7e3}``), the whole edge moves as one, by an unknown
    amount, under that resultant force (N; the edge's nodes share it as the structure
    needs). Components not named stay free, or take a support or displacement control.

    A displacement ``value`` is ``[ux, uy]`` (both imposed) or a table ``{x = ...}`` /
    ``{y = ...}``: components not given stay free. In Python, a body force ``value`` may also
    be a function ``f(x, y) -> (fx, fy)`` taking and returning arrays; it is evaluated at the
    nodes and lumped on their dual cells.

    With ``[steps]``, every load is scaled 1/count ... 1 over the steps, except those with
    ``constant = true``, which act in full at every step (a preload, self-weight). In a
    dynamic run (``[dynamics]``) a load acts in full, times its ``time`` function (a
    :class:`~decm_fast.scene.dynamics.TimeFunction`) where it has one.
    """

    kind: str
    at: tuple[float, float] | None = None
    force: tuple[float, float] | None = None
    edge: str | None = None
    value: Any = None
    delta: float | None = None
    constant: bool = False
    time: TimeFunction | None = None

    def __post_init__(self):
        choice("kind", self.kind, tuple(_LOAD_KEYS))
        flag("constant", self.constant)
        if self.time is not None and not isinstance(self.time, TimeFunction):
            raise SceneError("time", self.time, "must be a TimeFunction (in TOML an inline "
                             "table time = { kind = \"step\" | \"ramp\" | \"sine\" | "
                             "\"table\", ... })")
        used = _LOAD_KEYS[self.kind]
        for name in ("at", "force", "edge", "value", "delta"):
            v = getattr(self, name)
            if name in used and v is None:
                raise SceneError(name, MISSING_VALUE, f"is required for kind = {self.kind!r}")
            if name not in used and v is not None:
                raise SceneError(name, v, f"is not used by kind = {self.kind!r}")
        if self.kind == "point":
            object.__setattr__(self, "at", vector("at", self.at, span=COORDINATE, unit=" m"))
            object.__setattr__(self, "force", vector("force", self.force, span=LOAD, unit=" N"))
        elif self.kind == "traction":
            choice("edge", self.edge, EDGES)
            object.__setattr__(self, "value", vector("value", self.value, span=LOAD,
                                                     unit=" Pa"))
        elif self.kind == "body":
            if not callable(self.value):
                object.__setattr__(self, "value", vector("value", self.value, span=LOAD,
                                                         unit=" N/m^3"))
        elif self.kind == "displacement":
            choice("edge", self.edge, EDGES)
            v = self.value
            if isinstance(v, dict):
                bad = [k for k in v if k not in ("x", "y")]
                if bad or not v:
                    raise SceneError("value", v, "a table of displacement components must have "
                                     "keys 'x' and/or 'y'")
                comps = tuple(number(f"value.{k}", v[k], span=DISPLACEMENT, unit=" m")
                              if k in v else None for k in ("x", "y"))
            else:
                comps = vector("value", v, span=DISPLACEMENT, unit=" m")
            object.__setattr__(self, "value", comps)
        elif self.kind == "platen":
            choice("edge", self.edge, EDGES)
            v = self.value
            if not isinstance(v, dict) or not v or any(k not in ("x", "y") for k in v):
                raise SceneError("value", v, "a platen's value must be a table of resultant "
                                 "forces with keys 'x' and/or 'y' (N), e.g. {y = -3.0e4}")
            object.__setattr__(self, "value", tuple(
                number(f"value.{k}", v[k], span=LOAD, unit=" N") if k in v else None
                for k in ("x", "y")))
        else:
            object.__setattr__(self, "delta", number("delta", self.delta, span=TEMPERATURE,
                                                     unit=" K"))

    @property
    def components(self) -> tuple[int, ...]:
        """Imposed components of a displacement load, or a platen's (0: x, 1: y)."""
        return tuple(c for c in (0, 1) if self.value[c] is not None)


INTERFACE_KINDS = ("bonded", "contact", "cohesive")


@dataclass(frozen=True)
class Interface:
    """Twin-node behaviour on a set of element sides (every other side stays bonded).

    Select sides with ``between`` (``"rows"``: horizontal sides, ``"cols"``: vertical sides,
    ``"all"``), optionally restricted to the sides below the listed ``rows`` or right of the
    listed ``cols``; or list ``sides`` as pairs of adjacent elements ``[[r1, c1], [r2, c2]]``.
    ``kind``: ``"bonded"``, ``"contact"`` (unilateral, Coulomb ``friction``) or
    ``"cohesive"`` (bonded until the normal tension or the shear per tributary length exceeds
    ``tensile_strength`` or ``shear_strength`` (Pa), then contact; an omitted strength never
    breaks). A cohesive interface with ``cohesion`` (Pa) instead of ``shear_strength`` is the
    masonry joint (Lourenco & Rots 1997): Mohr-Coulomb in shear, ``|tau| <= cohesion +
    friction * sigma`` with sigma the compression, and ``tensile_strength`` its tension
    cut-off; once broken, it is Coulomb contact with the same ``friction``.
    """

    kind: str
    between: str | None = None
    sides: Any = None
    rows: tuple[int, ...] | None = None
    cols: tuple[int, ...] | None = None
    friction: float = 0.0
    tensile_strength: float | None = None
    shear_strength: float | None = None
    cohesion: float | None = None

    def __post_init__(self):
        choice("kind", self.kind, INTERFACE_KINDS)
        if (self.between is None) == (self.sides is None):
            raise SceneError("between", self.between, "give exactly one of between or sides")
        if self.between is not None:
            choice("between", self.between, ("rows", "cols", "all"))
            if self.rows is not None and self.between == "cols":
                raise SceneError("rows", self.rows, "selects horizontal sides; between = "
                                 "'cols' has none")
            if self.cols is not None and self.between == "rows":
                raise SceneError("cols", self.cols, "selects vertical sides; between = "
                                 "'rows' has none")
        else:
            if self.rows is not None or self.cols is not None:
                key = "rows" if self.rows is not None else "cols"
                raise SceneError(key, getattr(self, key), "is not used with sides")
            v = self.sides
            if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) == 0:
                raise SceneError("sides", v, "must be a non-empty list of [[r1, c1], [r2, c2]]")
            pairs = []
            for p in v:
                try:
                    (r1, c1), (r2, c2) = p
                    pairs.append(((integer("sides", r1), integer("sides", c1)),
                                  (integer("sides", r2), integer("sides", c2))))
                except (TypeError, ValueError, SceneError):
                    raise SceneError("sides", p, "each entry must be [[r1, c1], [r2, c2]]") \
                        from None
            object.__setattr__(self, "sides", tuple(pairs))
        for name in ("rows", "cols"):
            object.__setattr__(self, name, indices(name, getattr(self, name)))
        object.__setattr__(self, "friction", number("friction", self.friction,
                                                     nonnegative=True, span=FRICTION))
        if self.cohesion is not None and self.shear_strength is not None:
            raise SceneError("cohesion", self.cohesion, "and shear_strength are two shear "
                             "strengths: give cohesion (Mohr-Coulomb, cohesion + friction x "
                             "compression) or shear_strength (a constant), not both")
        for name in ("tensile_strength", "shear_strength", "cohesion"):
            v = getattr(self, name)
            if v is None:
                continue
            if self.kind != "cohesive":
                raise SceneError(name, v, f"applies to kind = 'cohesive' only, not "
                                 f"{self.kind!r}")
            object.__setattr__(self, name, number(name, v, nonnegative=True, span=LOAD,
                                                  unit=" Pa"))
        if self.kind == "bonded" and self.friction != 0.0:
            raise SceneError("friction", self.friction, "does nothing on a bonded interface")


@dataclass(frozen=True)
class Steps:
    """Incremental loading: loads scaled 1/count, 2/count ... 1 (``constant`` ones in full),
    or at the given load ``factors``, increasing to 1 (finer steps where the response
    changes fast: before a peak). With ``factors``, ``count`` is their number."""

    count: int | None = None
    factors: tuple[float, ...] | None = None

    def __post_init__(self):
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


@dataclass(frozen=True)
class Scene:
    """A complete DECM model. Construction validates everything that does not need a mesh.

    ``fracture`` (a :class:`Fracture`, ``[fracture]``) turns crack propagation on;
    ``cracks`` (:class:`Crack`, ``[[cracks]]``) are the initial cracks and notches.
    ``dynamics`` (a :class:`~decm_fast.scene.dynamics.Dynamics`, ``[dynamics]``) makes the
    run an explicit dynamic one, whose ``probes`` (``[[probes]]``) record points in time.
    """

    grid: Grid
    mesh: MeshOptions
    materials: dict[str, Material]
    supports: tuple[Support, ...]
    loads: tuple[Load, ...] = ()
    elements: Elements = field(default_factory=Elements)
    inclusions: tuple[Inclusion, ...] = ()
    analysis: Analysis = field(default_factory=Analysis)
    solver: SolverOptions = field(default_factory=SolverOptions)
    output: Output = field(default_factory=Output)
    interfaces: tuple[Interface, ...] = ()
    steps: Steps = field(default_factory=Steps)
    name: str = "scene"
    fracture: Fracture | None = None
    cracks: tuple[Crack, ...] = ()
    dynamics: Dynamics | None = None
    probes: tuple[Probe, ...] = ()

    def __post_init__(self):
        for name in ("supports", "loads", "inclusions", "interfaces", "cracks", "probes"):
            value = getattr(self, name)
            # a list of entries: one entry alone, None or a string is not one
            if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
                raise SceneError(name, value, "must be a list (or tuple) of entries, one per "
                                 "[[" + name + "]] table")
            object.__setattr__(self, name, tuple(value))
        if not isinstance(self.materials, dict):
            raise SceneError("materials", self.materials, "must be a table (a dict) of name -> "
                             "Material")
        object.__setattr__(self, "materials", dict(self.materials))
        checks.check_types(self, {"grid": Grid, "mesh": MeshOptions, "elements": Elements,
                                  "analysis": Analysis, "solver": SolverOptions, "output": Output,
                                  "steps": Steps, "supports": Support, "loads": Load,
                                  "inclusions": Inclusion, "interfaces": Interface,
                                  "materials": Material, "fracture": Fracture,
                                  "cracks": Crack, "dynamics": Dynamics, "probes": Probe},
                          optional=("fracture", "dynamics"))
        checks.check_scene(self)

    # names and indices used by the mesh and the results
    @property
    def material_names(self) -> tuple[str, ...]:
        """Material names in index order (``Result.material`` indexes this tuple)."""
        return tuple(self.materials)

    @property
    def material_table(self) -> tuple[Material, ...]:
        """The materials in index order: the table the triangles' material indices point into."""
        return tuple(self.materials[n] for n in self.material_names)

    def element_material(self, row: int, col: int) -> str:
        name = self.elements.material
        for ov in self.elements.override:
            if (ov.rows is None or row in ov.rows) and (ov.cols is None or col in ov.cols):
                name = ov.material
        return name

    def with_solver(self, **changes) -> Scene:
        """A copy with some solver options changed; ``None`` values are ignored.

        The new options are validated; errors name the ``solver.`` key.
        """
        changes = {k: v for k, v in changes.items() if v is not None}
        if not changes:
            return self
        try:
            solver = replace(self.solver, **changes)
        except SceneError as e:
            raise e.under("solver") from None
        # no cross-check of the scene reads the solver options: the rest stays checked
        # (checking it again cost a second per solve of a 64 x 64 grid of inclusions)
        out = copy.copy(self)
        object.__setattr__(out, "solver", solver)
        return out

    def relaxed_sides(self) -> dict:
        """The relaxed sides: ``(element a, element b) -> Interface`` for every side whose
        interface is contact or cohesive (a: the upper or left element; the last match wins)."""
        g = self.grid
        out: dict = {}
        for spec in self.interfaces:
            for key in selected_sides(spec, g.rows, g.cols):
                if spec.kind == "bonded":
                    out.pop(key, None)
                else:
                    out[key] = spec
        return out


def selected_sides(spec: Interface, R: int, C: int):
    """The sides an interface selects, as ``(element a, element b)``, a the upper or left."""
    if spec.sides is not None:
        for (r1, c1), (r2, c2) in spec.sides:
            yield ((r1, c1), (r2, c2)) if (r1, c1) < (r2, c2) else ((r2, c2), (r1, c1))
        return
    if spec.between in ("rows", "all"):  # horizontal sides below row r
        for r in spec.rows if spec.rows is not None else range(R - 1):
            for c in range(C):
                yield (r, c), (r + 1, c)
    if spec.between in ("cols", "all"):  # vertical sides right of column c
        for c in spec.cols if spec.cols is not None else range(C - 1):
            for r in range(R):
                yield (r, c), (r, c + 1)


