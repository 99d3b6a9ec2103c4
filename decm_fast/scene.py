"""Scenes: what a DECM run models, as frozen dataclasses, built in Python or read from TOML.

Every check that can be made before meshing is made when a :class:`Scene` is built, so bad
input fails before any work starts. Errors are :class:`SceneError`, which names the offending
key, as written in the TOML file, and its value.

Coordinates: element-level geometry (inclusions) uses the element's bottom-left corner as
origin; global positions (point loads, point supports) use the domain's bottom-left corner.
Row 0 is the top row, as in the paper.
"""

from __future__ import annotations

import math
import sys
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "Analysis",
    "ElementOverride",
    "Elements",
    "Grid",
    "Inclusion",
    "Load",
    "Material",
    "MeshOptions",
    "Output",
    "Scene",
    "SceneError",
    "SolverOptions",
    "Support",
    "load_scene",
    "scene_from_dict",
]

EDGES = ("bottom", "top", "left", "right")
VOID = "void"
METHODS = ("decm", "decm-fast", "decm-direct", "monolithic")
# A scene that would create more nodes than this is refused before meshing.
MAX_NODES = 20_000_000
MAX_ELEMENTS = 1_000_000
# Contour vertices per inclusion; more means inclusion_size is far too small for the shape.
MAX_CONTOUR = 200_000


class SceneError(ValueError):
    """A scene key has a bad value. ``key`` is the dotted TOML path, ``value`` what was given."""

    def __init__(self, key: str, value: Any, message: str):
        self.key = key
        self.value = value
        self.message = message
        super().__init__(f"{key} = {_show(value)}: {message}")

    def under(self, prefix: str) -> SceneError:
        """The same error with ``prefix`` put in front of the key."""
        key = f"{prefix}.{self.key}" if self.key and not self.key.startswith("[") else (
            f"{prefix}{self.key}")
        return SceneError(key, self.value, self.message)


class _Missing:
    def __repr__(self):
        return "(missing)"


MISSING_VALUE = _Missing()


def _plain(value: Any) -> Any:
    """Dataclasses to dicts, tuples to lists, numpy scalars to numbers: what TOML shows."""
    if callable(value) and not hasattr(value, "__dataclass_fields__"):
        return "<function>"
    if hasattr(value, "__dataclass_fields__"):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)
                if getattr(value, f.name) is not None}
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _show(value: Any) -> str:
    plain = _plain(value)
    text = plain if plain == "<function>" else repr(plain)
    return text if len(text) <= 160 else text[:157] + "..."


# ---------------------------------------------------------------------------------------------
# small validators; each raises SceneError(key, value, why)
# ---------------------------------------------------------------------------------------------


def _number(key, value, *, positive=False, nonnegative=False, lo=None, hi=None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise SceneError(key, value, "must be a number")
    x = float(value)
    if not math.isfinite(x):
        raise SceneError(key, value, "must be finite")
    if positive and x <= 0:
        raise SceneError(key, value, "must be positive")
    if nonnegative and x < 0:
        raise SceneError(key, value, "must not be negative")
    if lo is not None and not x > lo:
        raise SceneError(key, value, f"must be greater than {lo}")
    if hi is not None and not x < hi:
        raise SceneError(key, value, f"must be less than {hi}")
    return x


def _integer(key, value, *, positive=False) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise SceneError(key, value, "must be an integer")
    if positive and value <= 0:
        raise SceneError(key, value, "must be a positive integer")
    return int(value)


def _vector(key, value, n=2, **kw) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != n:
        raise SceneError(key, value, f"must be a list of {n} numbers")
    try:
        return tuple(_number(key, v, **kw) for v in value)
    except SceneError:
        raise SceneError(key, value, f"must be a list of {n} finite numbers"
                         + (" > 0" if kw.get("positive") else "")) from None


def _choice(key, value, choices) -> str:
    if not isinstance(value, str) or value not in choices:
        raise SceneError(key, value, "must be one of " + ", ".join(repr(c) for c in choices))
    return value


def _string(key, value) -> str:
    if not isinstance(value, str) or not value:
        raise SceneError(key, value, "must be a non-empty string")
    return value


def _positive_list(key, value) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) == 0:
        raise SceneError(key, value, "must be a non-empty list of positive numbers")
    out = []
    for v in value:
        try:
            out.append(_number(key, v, positive=True))
        except SceneError:
            raise SceneError(key, value, "must be a non-empty list of positive numbers") from None
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# the dataclasses
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Analysis:
    """Plane model and out-of-plane thickness (m)."""

    type: str = "plane_stress"
    thickness: float = 1.0

    def __post_init__(self):
        _choice("type", self.type, ("plane_stress", "plane_strain"))
        object.__setattr__(self, "thickness", _number("thickness", self.thickness, positive=True))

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
        rows = _integer("rows", self.rows, positive=True)
        cols = _integer("cols", self.cols, positive=True)
        for name, n in (("rows", rows), ("cols", cols)):
            if n > MAX_ELEMENTS:
                raise SceneError(name, n, f"is more than {MAX_ELEMENTS:,} elements")
        if rows * cols > MAX_ELEMENTS:
            raise SceneError("rows", rows, f"rows x cols = {rows * cols:,} elements is more than "
                             f"{MAX_ELEMENTS:,}")
        if self.size is not None:
            if self.widths is not None or self.heights is not None:
                raise SceneError("size", self.size, "give either size or widths/heights, not both")
            w, h = _vector("size", self.size, positive=True)
            widths, heights = (w,) * cols, (h,) * rows
            size = (w, h)
        else:
            if self.widths is None or self.heights is None:
                missing = "widths" if self.widths is None else "heights"
                raise SceneError(missing, MISSING_VALUE, "give size, or both widths and heights")
            widths = _positive_list("widths", self.widths)
            heights = _positive_list("heights", self.heights)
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
        size = _number("size", self.size, positive=True)
        inc = size if self.inclusion_size is None else _number(
            "inclusion_size", self.inclusion_size, positive=True)
        if inc > size:
            raise SceneError("inclusion_size", self.inclusion_size,
                             f"must not exceed size = {size} (it is the refined size)")
        _choice("dual", self.dual, ("barycentric", "voronoi"))
        grading = _number("grading", self.grading, positive=True)
        angle = _number("min_angle", self.min_angle, positive=True)
        if angle > 34.0:
            raise SceneError("min_angle", self.min_angle,
                             "must be at most 34 degrees (Triangle may not terminate above)")
        for name, value in (("size", size), ("inclusion_size", inc), ("grading", grading),
                            ("min_angle", angle)):
            object.__setattr__(self, name, value)


@dataclass(frozen=True)
class Material:
    """Linear elastic isotropic material: E (Pa), nu, thermal expansion alpha (1/K)."""

    E: float
    nu: float
    alpha: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "E", _number("E", self.E, positive=True))
        object.__setattr__(self, "nu", _number("nu", self.nu, lo=-1.0, hi=0.5))
        object.__setattr__(self, "alpha", _number("alpha", self.alpha))


def _index_list(key, value, upper) -> tuple[int, ...] | None:
    if value is None:
        return None
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) == 0:
        raise SceneError(key, value, "must be a non-empty list of indices")
    out = []
    for v in value:
        i = _integer(key, v)
        if not 0 <= i < upper:
            raise SceneError(key, list(value), f"index {i} is outside 0..{upper - 1}")
        out.append(i)
    return tuple(out)


@dataclass(frozen=True)
class ElementOverride:
    """Give the elements in the selected ``rows`` and ``cols`` (default: all) another material."""

    material: str
    rows: tuple[int, ...] | None = None
    cols: tuple[int, ...] | None = None

    def __post_init__(self):
        _string("material", self.material)
        for name in ("rows", "cols"):
            v = getattr(self, name)
            if v is None:
                continue
            if isinstance(v, (str, bytes, dict)) or not hasattr(v, "__len__") or len(v) == 0 \
                    or any(isinstance(i, bool) or not isinstance(i, (int, np.integer)) for i in v):
                raise SceneError(name, v, "must be a non-empty list of integer indices")
            object.__setattr__(self, name, tuple(int(i) for i in v))


@dataclass(frozen=True)
class Elements:
    """Default material of the discrete elements and per-element overrides (last one wins)."""

    material: str = "matrix"
    override: tuple[ElementOverride, ...] = ()

    def __post_init__(self):
        _string("material", self.material)
        object.__setattr__(self, "override", tuple(self.override))


@dataclass(frozen=True)
class Inclusion:
    """A sub-domain of another material inside discrete elements, in element coordinates.

    ``shape``: ``"circle"`` (``center``, ``radius``), ``"ellipse"`` (``center``,
    ``semi_axes = [a, b]``, ``angle`` in degrees) or ``"polygon"`` (``vertices``).
    ``material = "void"`` makes a hole. ``elements``: ``"all"`` or a list of [row, col].
    """

    shape: str
    material: str
    center: tuple[float, float] | None = None
    radius: float | None = None
    semi_axes: tuple[float, float] | None = None
    angle: float = 0.0
    vertices: tuple[tuple[float, float], ...] | None = None
    elements: Any = "all"

    def __post_init__(self):
        _choice("shape", self.shape, ("circle", "ellipse", "polygon"))
        _string("material", self.material)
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
            object.__setattr__(self, "center", _vector("center", self.center))
        if self.shape == "circle":
            if self.radius is None:
                raise SceneError("radius", MISSING_VALUE, "is required for shape = 'circle'")
            object.__setattr__(self, "radius", _number("radius", self.radius, positive=True))
        elif self.shape == "ellipse":
            if self.semi_axes is None:
                raise SceneError("semi_axes", MISSING_VALUE, "is required for shape = 'ellipse'")
            object.__setattr__(self, "semi_axes",
                               _vector("semi_axes", self.semi_axes, positive=True))
            object.__setattr__(self, "angle", _number("angle", self.angle))
        else:
            v = self.vertices
            if v is None:
                raise SceneError("vertices", MISSING_VALUE, "is required for shape = 'polygon'")
            if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) < 3:
                raise SceneError("vertices", v, "must be a list of at least 3 [x, y] points")
            pts = tuple(_vector("vertices", p) for p in v)
            arr = np.asarray(pts)
            ext = float(np.ptp(arr, axis=0).max())
            for a in range(len(arr)):
                close = np.flatnonzero(np.abs(arr[a + 1:] - arr[a]).max(axis=1) <= 1e-12 * ext)
                if len(close):
                    raise SceneError("vertices", pts, f"vertex {list(pts[a])} is repeated "
                                     f"(positions {a} and {a + 1 + int(close[0])})")
            if _self_intersects(arr):
                raise SceneError("vertices", pts, "polygon intersects itself")
            if abs(_signed_area(arr)) <= 1e-12 * ext**2:
                raise SceneError("vertices", pts, "polygon has zero area")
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
                    pairs.append((_integer("elements", p[0]), _integer("elements", p[1])))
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
            return float(np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1).sum())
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
            if _signed_area(pts) < 0:
                pts = pts[::-1]
            out = []
            for a, b in zip(pts, np.roll(pts, -1, axis=0)):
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
            _choice("edge", self.edge, EDGES)
        else:
            object.__setattr__(self, "point", _vector("point", self.point))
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
}


@dataclass(frozen=True)
class Load:
    """One load: ``point`` force (N) ``at`` a global position, uniform ``traction`` (Pa) on an
    ``edge``, ``body`` force (N/m^3), uniform ``temperature`` change ``delta`` (K), or an
    imposed ``displacement`` (m) of a domain ``edge`` (displacement control).

    A displacement ``value`` is ``[ux, uy]`` (both imposed) or a table ``{x = ...}`` /
    ``{y = ...}``: components not given stay free. In Python, a body force ``value`` may also
    be a function ``f(x, y) -> (fx, fy)`` taking and returning arrays; it is evaluated at the
    nodes and lumped on their dual cells.

    With ``[steps]``, every load is scaled 1/count ... 1 over the steps, except those with
    ``constant = true``, which act in full at every step (a preload, self-weight).
    """

    kind: str
    at: tuple[float, float] | None = None
    force: tuple[float, float] | None = None
    edge: str | None = None
    value: Any = None
    delta: float | None = None
    constant: bool = False

    def __post_init__(self):
        _choice("kind", self.kind, tuple(_LOAD_KEYS))
        if not isinstance(self.constant, bool):
            raise SceneError("constant", self.constant, "must be true or false")
        used = _LOAD_KEYS[self.kind]
        for name in ("at", "force", "edge", "value", "delta"):
            v = getattr(self, name)
            if name in used and v is None:
                raise SceneError(name, MISSING_VALUE, f"is required for kind = {self.kind!r}")
            if name not in used and v is not None:
                raise SceneError(name, v, f"is not used by kind = {self.kind!r}")
        if self.kind == "point":
            object.__setattr__(self, "at", _vector("at", self.at))
            object.__setattr__(self, "force", _vector("force", self.force))
        elif self.kind == "traction":
            _choice("edge", self.edge, EDGES)
            object.__setattr__(self, "value", _vector("value", self.value))
        elif self.kind == "body":
            if not callable(self.value):
                object.__setattr__(self, "value", _vector("value", self.value))
        elif self.kind == "displacement":
            _choice("edge", self.edge, EDGES)
            v = self.value
            if isinstance(v, dict):
                bad = [k for k in v if k not in ("x", "y")]
                if bad or not v:
                    raise SceneError("value", v, "a table of displacement components must have "
                                     "keys 'x' and/or 'y'")
                comps = tuple(_number(f"value.{k}", v[k]) if k in v else None
                              for k in ("x", "y"))
            else:
                comps = _vector("value", v)
            object.__setattr__(self, "value", comps)
        else:
            object.__setattr__(self, "delta", _number("delta", self.delta))

    @property
    def components(self) -> tuple[int, ...]:
        """Imposed components of a displacement load (0: x, 1: y)."""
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
    breaks).
    """

    kind: str
    between: str | None = None
    sides: Any = None
    rows: tuple[int, ...] | None = None
    cols: tuple[int, ...] | None = None
    friction: float = 0.0
    tensile_strength: float | None = None
    shear_strength: float | None = None

    def __post_init__(self):
        _choice("kind", self.kind, INTERFACE_KINDS)
        if (self.between is None) == (self.sides is None):
            raise SceneError("between", self.between, "give exactly one of between or sides")
        if self.between is not None:
            _choice("between", self.between, ("rows", "cols", "all"))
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
                    pairs.append(((_integer("sides", r1), _integer("sides", c1)),
                                  (_integer("sides", r2), _integer("sides", c2))))
                except (TypeError, ValueError, SceneError):
                    raise SceneError("sides", p, "each entry must be [[r1, c1], [r2, c2]]") \
                        from None
            object.__setattr__(self, "sides", tuple(pairs))
        for name in ("rows", "cols"):
            v = getattr(self, name)
            if v is not None:
                if isinstance(v, (str, bytes, dict)) or not hasattr(v, "__len__") or not v \
                        or any(isinstance(i, bool) or not isinstance(i, (int, np.integer))
                               for i in v):
                    raise SceneError(name, v, "must be a non-empty list of integer indices")
                object.__setattr__(self, name, tuple(int(i) for i in v))
        object.__setattr__(self, "friction", _number("friction", self.friction,
                                                     nonnegative=True))
        for name in ("tensile_strength", "shear_strength"):
            v = getattr(self, name)
            if v is None:
                continue
            if self.kind != "cohesive":
                raise SceneError(name, v, f"applies to kind = 'cohesive' only, not "
                                 f"{self.kind!r}")
            object.__setattr__(self, name, _number(name, v, nonnegative=True))
        if self.kind == "bonded" and self.friction != 0.0:
            raise SceneError("friction", self.friction, "does nothing on a bonded interface")


@dataclass(frozen=True)
class Steps:
    """Incremental loading: loads scaled 1/count, 2/count ... 1 (``constant`` ones in full)."""

    count: int = 1

    def __post_init__(self):
        n = _integer("count", self.count, positive=True)
        if n > 100_000:
            raise SceneError("count", n, "is more than 100,000 steps")


@dataclass(frozen=True)
class SolverOptions:
    """How to solve: ``method`` ``"decm"`` (the paper's stabilisation), ``"decm-fast"`` (the
    same twin-node problem by BDDC-preconditioned conjugate gradients), ``"decm-direct"``
    (the condensed twin-node problem factorized) or ``"monolithic"`` (the reference).

    ``tol`` is the relative twin-node displacement gap that ends the outer (row-level)
    loop, ``inner_tol`` the one that ends each row stabilisation (default ``tol / 10``: the
    inner loops must be tighter than the outer one, or their residue becomes a floor the
    outer gap cannot get under). ``max_cycles`` bounds each loop. ``check`` also solves
    monolithically and reports the difference (only for the decm methods). For
    ``decm-fast``, ``tol`` bounds the relative preconditioned residual and ``max_cycles`` the
    iterations.
    """

    method: str = "decm"
    tol: float = 1e-8
    max_cycles: int = 1000
    check: bool = True
    inner_tol: float | None = None

    def __post_init__(self):
        _choice("method", self.method, METHODS)
        tol = _number("tol", self.tol, positive=True)
        if tol >= 1.0:
            raise SceneError("tol", self.tol, "must be less than 1 (it is a relative gap)")
        object.__setattr__(self, "tol", tol)
        if self.inner_tol is not None:
            inner = _number("inner_tol", self.inner_tol, positive=True)
            if inner > tol:
                raise SceneError("inner_tol", self.inner_tol, f"must not exceed tol = {tol:g}")
            object.__setattr__(self, "inner_tol", inner)
        object.__setattr__(self, "max_cycles", _integer("max_cycles", self.max_cycles,
                                                        positive=True))
        if not isinstance(self.check, bool):
            raise SceneError("check", self.check, "must be true or false")


@dataclass(frozen=True)
class Output:
    """What a run writes. ``amplification`` is the displacement factor k of the deformed plot
    (0: chosen so that the largest displacement is 8% of the domain); ``levels`` the number
    of discrete colour ranges of the stress maps."""

    figures: bool = True
    vtu: bool = True
    amplification: float = 0.0
    levels: int = 10

    def __post_init__(self):
        for name in ("figures", "vtu"):
            if not isinstance(getattr(self, name), bool):
                raise SceneError(name, getattr(self, name), "must be true or false")
        object.__setattr__(self, "amplification",
                           _number("amplification", self.amplification, nonnegative=True))
        levels = _integer("levels", self.levels, positive=True)
        if not 4 <= levels <= 64:
            raise SceneError("levels", self.levels, "must be between 4 and 64")


@dataclass(frozen=True)
class Scene:
    """A complete DECM model. Construction validates everything that does not need a mesh."""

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

    def __post_init__(self):
        for name in ("supports", "loads", "inclusions", "interfaces"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "materials", dict(self.materials))
        _check_types(self)
        _check_scene(self)

    # names and indices used by the mesh and the results
    @property
    def material_names(self) -> tuple[str, ...]:
        """Material names in index order (``Result.material`` indexes this tuple)."""
        return tuple(self.materials)

    def element_material(self, row: int, col: int) -> str:
        name = self.elements.material
        for ov in self.elements.override:
            if (ov.rows is None or row in ov.rows) and (ov.cols is None or col in ov.cols):
                name = ov.material
        return name

    @property
    def inner_tol(self) -> float:
        """The row stabilisation tolerance: ``solver.inner_tol``, or ``solver.tol / 10``."""
        s = self.solver
        return s.inner_tol if s.inner_tol is not None else s.tol / 10

    def with_solver(self, **changes) -> Scene:
        """A copy with some solver options changed; ``None`` values are ignored.

        The new options are validated; errors name the ``solver.`` key.
        """
        changes = {k: v for k, v in changes.items() if v is not None}
        if not changes:
            return self
        try:
            return replace(self, solver=replace(self.solver, **changes))
        except SceneError as e:
            raise e.under("solver") from None


def _check_types(scene: Scene) -> None:
    expect = {"grid": Grid, "mesh": MeshOptions, "elements": Elements, "analysis": Analysis,
              "solver": SolverOptions, "output": Output, "steps": Steps}
    for name, cls in expect.items():
        if not isinstance(getattr(scene, name), cls):
            raise SceneError(name, getattr(scene, name), f"must be a {cls.__name__}")
    for name, cls in (("supports", Support), ("loads", Load), ("inclusions", Inclusion),
                      ("interfaces", Interface)):
        for i, item in enumerate(getattr(scene, name)):
            if not isinstance(item, cls):
                raise SceneError(f"{name}[{i}]", item, f"must be a {cls.__name__}")
    for k, m in scene.materials.items():
        if not isinstance(m, Material):
            raise SceneError(f"materials.{k}", m, "must be a Material")


def _check_scene(s: Scene) -> None:
    """Cross-checks between sections: names, indices, geometry, supports, size."""
    g = s.grid
    W, H = g.extent
    tol = 1e-9 * max(W, H)
    if not s.materials:
        raise SceneError("materials", {}, "define at least one material")
    if VOID in s.materials:
        raise SceneError(f"materials.{VOID}", s.materials[VOID],
                         "the name 'void' is reserved for holes")

    def known(key, name, allow_void=False):
        if name == VOID and allow_void:
            return
        if name == VOID:
            raise SceneError(key, name, "an element cannot be made of 'void'")
        if name not in s.materials:
            raise SceneError(key, name, "unknown material; defined: "
                             + ", ".join(repr(m) for m in s.materials))

    known("elements.material", s.elements.material)
    for i, ov in enumerate(s.elements.override):
        key = f"elements.override[{i}]"
        known(f"{key}.material", ov.material)
        _index_list(f"{key}.rows", ov.rows, g.rows)
        _index_list(f"{key}.cols", ov.cols, g.cols)

    # sizes first: the geometric checks below build contours
    matrix_nodes, contour_nodes = _node_estimate(s)
    if matrix_nodes + contour_nodes > MAX_NODES:
        key = "size" if matrix_nodes >= contour_nodes else "inclusion_size"
        raise SceneError(f"mesh.{key}", getattr(s.mesh, key), f"would create about "
                         f"{matrix_nodes + contour_nodes:.3g} nodes (limit {MAX_NODES:.0e}); "
                         "use a larger size")
    for i, inc in enumerate(s.inclusions):
        n = inc.perimeter() / s.mesh.inclusion_size
        if n > MAX_CONTOUR:
            raise SceneError("mesh.inclusion_size", s.mesh.inclusion_size,
                             f"would put about {n:.3g} points on the contour of inclusions[{i}] "
                             f"(limit {MAX_CONTOUR:,}); use a larger size")

    per_element: dict[tuple[int, int], list[int]] = {}
    for i, inc in enumerate(s.inclusions):
        key = f"inclusions[{i}]"
        known(f"{key}.material", inc.material, allow_void=True)
        if inc.elements == "all":
            targets = [(r, c) for r in range(g.rows) for c in range(g.cols)]
        else:
            targets = list(inc.elements)
            for r, c in targets:
                if not (0 <= r < g.rows and 0 <= c < g.cols):
                    raise SceneError(f"{key}.elements", inc.elements,
                                     f"element [{r}, {c}] is outside the {g.rows} x {g.cols} grid")
        lo, hi = _bounding_box(inc)
        for r, c in targets:
            w, h = g.widths[c], g.heights[r]
            et = 1e-9 * max(w, h)
            if lo[0] < -et or lo[1] < -et or hi[0] > w + et or hi[1] > h + et:
                if inc.shape == "polygon":
                    what = "vertices"
                else:
                    inside = -et <= inc.center[0] <= w + et and -et <= inc.center[1] <= h + et
                    what = ("radius" if inc.shape == "circle" else "semi_axes") if inside \
                        else "center"
                raise SceneError(f"{key}.{what}", getattr(inc, what),
                                 f"the inclusion leaves element [{r}, {c}] "
                                 f"(size {w:g} x {h:g}; coordinates are element-local)")
            per_element.setdefault((r, c), []).append(i)
    for (r, c), idx in per_element.items():
        for a in range(len(idx)):
            for b in range(a + 1, len(idx)):
                ia, ib = s.inclusions[idx[a]], s.inclusions[idx[b]]
                if _inclusions_overlap(ia, ib, s.mesh.inclusion_size):
                    raise SceneError(f"inclusions[{idx[b]}]", _inclusion_summary(ib),
                                     f"overlaps inclusions[{idx[a]}] in element [{r}, {c}]")
    if not s.supports:
        raise SceneError("supports", [], "at least one support is needed; without one the "
                         "stiffness is singular")
    fixed_pts = []
    for i, sup in enumerate(s.supports):
        if sup.point is not None:
            _check_inside(f"supports[{i}].point", sup.point, W, H, tol)
            _check_not_in_void(s, f"supports[{i}].point", sup.point)
            fixed_pts.append((np.asarray(sup.point), sup.components))
        else:
            a, b = _edge_ends(sup.edge, W, H)
            for p in (a, b, 0.5 * (a + b)):
                fixed_pts.append((p, sup.components))
    driven = {}  # (edge, component) -> load index: displacement control holds the body too
    for i, ld in enumerate(s.loads):
        if ld.kind != "displacement":
            continue
        for c in ld.components:
            for j, sup in enumerate(s.supports):
                if sup.edge == ld.edge and c in sup.components:
                    raise SceneError(f"loads[{i}].value", list(ld.value), f"imposes "
                                     f"{'xy'[c]} on edge {ld.edge!r}, which supports[{j}] "
                                     "already fixes")
            if (ld.edge, c) in driven:
                raise SceneError(f"loads[{i}].value", list(ld.value), f"imposes {'xy'[c]} on "
                                 f"edge {ld.edge!r}, as loads[{driven[ld.edge, c]}] does")
            driven[ld.edge, c] = i
        a, b = _edge_ends(ld.edge, W, H)
        for p in (a, b, 0.5 * (a + b)):
            fixed_pts.append((p, ld.components))
    _check_rigid_modes(fixed_pts, s.supports)
    _check_interfaces(s, tol)
    first_temperature = None
    for i, ld in enumerate(s.loads):
        key = f"loads[{i}]"
        if ld.kind == "point":
            _check_inside(f"{key}.at", ld.at, W, H, tol)
            _check_not_in_void(s, f"{key}.at", ld.at)
        if ld.kind == "temperature":
            if first_temperature is not None:
                raise SceneError(f"{key}.kind", ld.kind, f"a second temperature load (the first "
                                 f"is loads[{first_temperature}]); the change is uniform, give "
                                 "one")
            first_temperature = i
            if all(m.alpha == 0.0 for m in s.materials.values()):
                raise SceneError(f"{key}.delta", ld.delta, "no material has a thermal expansion "
                                 "coefficient alpha, so this load would do nothing")


def interface_sides(scene: Scene) -> dict:
    """The relaxed sides: ``(element a, element b) -> Interface`` for every side whose
    interface is contact or cohesive (a: the upper or left element; the last match wins)."""
    g = scene.grid
    out: dict = {}
    for spec in scene.interfaces:
        for key in _selected_sides(spec, g.rows, g.cols):
            if spec.kind == "bonded":
                out.pop(key, None)
            else:
                out[key] = spec
    return out


def _selected_sides(spec: Interface, R: int, C: int):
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


def _check_interfaces(s: Scene, tol: float) -> None:
    g = s.grid
    for i, spec in enumerate(s.interfaces):
        key = f"interfaces[{i}]"
        if spec.sides is not None:
            for j, ((r1, c1), (r2, c2)) in enumerate(spec.sides):
                pair, where = [[r1, c1], [r2, c2]], f"{key}.sides[{j}]"
                for r, c in ((r1, c1), (r2, c2)):
                    if not (0 <= r < g.rows and 0 <= c < g.cols):
                        raise SceneError(where, pair, f"element [{r}, {c}] is outside the "
                                         f"{g.rows} x {g.cols} grid")
                if abs(r1 - r2) + abs(c1 - c2) != 1:
                    raise SceneError(where, pair, "these elements do not share a side")
        if spec.rows is not None:
            for r in spec.rows:
                if not 0 <= r < g.rows - 1:
                    raise SceneError(f"{key}.rows", list(spec.rows), f"row {r} has no side below "
                                     f"it inside the grid (rows 0..{g.rows - 2} do)")
        if spec.cols is not None:
            for c in spec.cols:
                if not 0 <= c < g.cols - 1:
                    raise SceneError(f"{key}.cols", list(spec.cols), f"column {c} has no side "
                                     f"right of it inside the grid (columns 0..{g.cols - 2} do)")
        if spec.between == "rows" and g.rows < 2 or spec.between == "cols" and g.cols < 2:
            raise SceneError(f"{key}.between", spec.between, f"the {g.rows} x {g.cols} grid has "
                             "no such sides")
    relaxed = interface_sides(s)
    if not relaxed:
        return
    xl, yl = g.x_lines(), g.y_lines()

    def on_relaxed(p):
        for (ra, ca), (rb, cb) in relaxed:
            if ra == rb:  # vertical side at x = xl[cb], rows span
                if abs(p[0] - xl[cb]) <= tol and yl[ra + 1] - tol <= p[1] <= yl[ra] + tol:
                    return (ra, ca), (rb, cb)
            elif abs(p[1] - yl[rb]) <= tol and xl[ca] - tol <= p[0] <= xl[ca + 1] + tol:
                return (ra, ca), (rb, cb)
        return None

    for i, ld in enumerate(s.loads):
        if ld.kind == "point" and (side := on_relaxed(ld.at)):
            raise SceneError(f"loads[{i}].at", list(ld.at), f"lies on the relaxed side between "
                             f"elements {list(side[0])} and {list(side[1])}: its twin nodes "
                             "separate there, so the load has no single node; move it off")
    for i, sup in enumerate(s.supports):
        if sup.point is not None and (side := on_relaxed(sup.point)):
            raise SceneError(f"supports[{i}].point", list(sup.point), "lies on the relaxed side "
                             f"between elements {list(side[0])} and {list(side[1])}")


def _bounding_box(inc: Inclusion) -> tuple[np.ndarray, np.ndarray]:
    """Exact bounding box of the inclusion's shape (element coordinates)."""
    if inc.shape == "polygon":
        v = np.asarray(inc.vertices)
        return v.min(axis=0), v.max(axis=0)
    c = np.asarray(inc.center)
    if inc.shape == "circle":
        return c - inc.radius, c + inc.radius
    a, b = inc.semi_axes
    phi = math.radians(inc.angle)
    half = np.array([math.hypot(a * math.cos(phi), b * math.sin(phi)),
                     math.hypot(a * math.sin(phi), b * math.cos(phi))])
    return c - half, c + half


def _inclusions_overlap(ia: Inclusion, ib: Inclusion, target: float) -> bool:
    """Whether two inclusions share area (touching at points or along edges is allowed)."""
    pa, pb = ia.contour(target), ib.contour(target)
    if _polygons_overlap(pa, pb):
        return True
    # coincident contours neither cross nor have vertices strictly inside: test interiors
    qa, qb = _inner_point(ia, pa), _inner_point(ib, pb)
    return bool(_points_in_polygon(qa[None], pb, strict=True)[0]
                or _points_in_polygon(qb[None], pa, strict=True)[0])


def _inner_point(inc: Inclusion, poly: np.ndarray) -> np.ndarray:
    """A point strictly inside the inclusion: the centre of a circle or ellipse."""
    return np.asarray(inc.center, dtype=float) if inc.center is not None else interior_point(poly)


def interior_point(poly: np.ndarray) -> np.ndarray:
    """A point strictly inside a simple polygon: the centroid of its largest triangle."""
    import triangle as tr

    n = len(poly)
    seg = np.column_stack([np.arange(n), (np.arange(n) + 1) % n])
    t = tr.triangulate({"vertices": poly, "segments": seg}, "pQ")
    p = t["vertices"][t["triangles"]]
    area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    return p[np.argmax(area)].mean(axis=0)


def _inclusion_extent(inc: Inclusion) -> float:
    if inc.shape == "circle":
        return 2 * inc.radius
    if inc.shape == "ellipse":
        return 2 * min(inc.semi_axes)
    return float(np.ptp(np.asarray(inc.vertices), axis=0).max())


def _inclusion_summary(inc: Inclusion) -> dict:
    return {k: getattr(inc, k) for k in ("shape", "center", "radius", "semi_axes", "vertices")
            if getattr(inc, k) is not None}


def _edge_ends(edge, W, H):
    return {"bottom": (np.array([0.0, 0.0]), np.array([W, 0.0])),
            "top": (np.array([0.0, H]), np.array([W, H])),
            "left": (np.array([0.0, 0.0]), np.array([0.0, H])),
            "right": (np.array([W, 0.0]), np.array([W, H]))}[edge]


def _check_inside(key, p, W, H, tol):
    if not (-tol <= p[0] <= W + tol and -tol <= p[1] <= H + tol):
        raise SceneError(key, list(p), f"lies outside the domain [0, {W:g}] x [0, {H:g}] "
                         "(coordinates are global, origin at the bottom-left corner)")


def _check_not_in_void(s: Scene, key, p):
    g = s.grid
    xl, yl = g.x_lines(), g.y_lines()
    for r in range(g.rows):
        for c in range(g.cols):
            x0, y0 = xl[c], yl[r + 1]
            if not (x0 <= p[0] <= xl[c + 1] and y0 <= p[1] <= yl[r]):
                continue
            for i, inc in enumerate(s.inclusions):
                if inc.material == VOID and inc.applies_to(r, c):
                    poly = inc.contour(s.mesh.inclusion_size)
                    if _point_in_polygon(np.array([p[0] - x0, p[1] - y0]), poly, strict=True):
                        raise SceneError(key, list(p), f"lies inside the hole inclusions[{i}] "
                                         f"of element [{r}, {c}]")


def _check_rigid_modes(fixed_pts, supports):
    rows = []
    for p, comps in fixed_pts:
        for c in comps:
            # rigid modes: translation x, translation y, rotation about the origin
            rows.append([1.0, 0.0, -p[1]] if c == 0 else [0.0, 1.0, p[0]])
    A = np.asarray(rows)
    rank = np.linalg.matrix_rank(A / np.maximum(np.abs(A).max(axis=0), 1e-300), tol=1e-9)
    if rank < 3:
        names = [f"edge {s.edge!r}" if s.edge else f"point {list(s.point)}" for s in supports]
        raise SceneError("supports", [f"{n} fix {list(s.fix)}" for n, s in zip(names, supports)],
                         "leave a rigid-body motion free; the stiffness would be singular")


def _node_estimate(s: Scene) -> tuple[float, float]:
    """Rough node counts of the matrix (from ``size``) and of the refined zones (contours)."""
    W, H = s.grid.extent
    # divide twice: size**2 may underflow to zero
    n = W * H / 0.433 / s.mesh.size / s.mesh.size
    m = 0.0
    for inc in s.inclusions:
        k = s.grid.n_elements if inc.elements == "all" else len(inc.elements)
        ext = _inclusion_extent(inc)
        m += k * 4 * ext / s.mesh.inclusion_size * max(1.0, s.mesh.size / s.mesh.inclusion_size)
    return n, m


# ---------------------------------------------------------------------------------------------
# plane geometry helpers (small polygons; used by validation and by the mesher)
# ---------------------------------------------------------------------------------------------


def _signed_area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _segments_cross(a0, a1, b0, b1) -> np.ndarray:
    """Proper crossings between every segment of set a and every segment of set b."""
    def orient(p, q, r):
        return ((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))
    A0, A1 = a0[:, None, :], a1[:, None, :]
    B0, B1 = b0[None, :, :], b1[None, :, :]
    d1, d2 = orient(A0, A1, B0), orient(A0, A1, B1)
    d3, d4 = orient(B0, B1, A0), orient(B0, B1, A1)
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def _self_intersects(p: np.ndarray) -> bool:
    n = len(p)
    a0, a1 = p, np.roll(p, -1, axis=0)
    X = _segments_cross(a0, a1, a0, a1)
    idx = np.arange(n)
    step = np.abs(idx[:, None] - idx[None, :])
    near = (step <= 1) | (step == n - 1)  # neighbouring edges share a vertex
    return bool((X & ~near).any())


def _points_in_polygon(q: np.ndarray, p: np.ndarray, strict=False) -> np.ndarray:
    """Even-odd test of the points q (n, 2) against polygon p; ``strict`` excludes the contour."""
    q = np.atleast_2d(q)
    x, y = p[None, :, 0], p[None, :, 1]
    xn, yn = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    qx, qy = q[:, 0:1], q[:, 1:2]
    cond = (y > qy) != (yn > qy)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x + (qy - y) * (xn - x) / (yn - y)
    inside = (np.count_nonzero(cond & (qx < xc), axis=1) % 2).astype(bool)
    if strict:
        d = _distance_to_segments(q, p, np.roll(p, -1, axis=0))
        inside &= d > 1e-12 * np.ptp(p, axis=0).max()
    return inside


def _point_in_polygon(q: np.ndarray, p: np.ndarray, strict=False) -> bool:
    return bool(_points_in_polygon(np.asarray(q, dtype=float)[None, :], p, strict)[0])


def _distance_to_segments(q: np.ndarray, a: np.ndarray, b: np.ndarray,
                          each: bool = False) -> np.ndarray:
    """Distance from each point q (n, 2) to the nearest of the segments a-b (m, 2), or with
    ``each`` to every segment (n, m)."""
    ab = b - a
    L2 = np.maximum((ab**2).sum(1), 1e-300)
    out = np.full((len(q), len(a)) if each else len(q), np.inf)
    for start in range(0, len(q), 4096):
        Q = q[start:start + 4096, None, :]
        t = np.clip(((Q - a[None]) * ab[None]).sum(-1) / L2[None], 0.0, 1.0)
        d = np.sqrt(((a[None] + t[..., None] * ab[None] - Q) ** 2).sum(-1))
        out[start:start + 4096] = d if each else d.min(axis=1)
    return out


def _polygons_overlap(pa: np.ndarray, pb: np.ndarray) -> bool:
    if _segments_cross(pa, np.roll(pa, -1, axis=0), pb, np.roll(pb, -1, axis=0)).any():
        return True
    return bool(_points_in_polygon(pa, pb, strict=True).any()
                or _points_in_polygon(pb, pa, strict=True).any())


# ---------------------------------------------------------------------------------------------
# TOML
# ---------------------------------------------------------------------------------------------

_SECTIONS = {
    "analysis": Analysis,
    "grid": Grid,
    "mesh": MeshOptions,
    "elements": Elements,
    "solver": SolverOptions,
    "output": Output,
    "steps": Steps,
}
_LISTS = {"inclusions": Inclusion, "supports": Support, "loads": Load, "interfaces": Interface}


def _build(cls, data, key):
    if not isinstance(data, dict):
        raise SceneError(key, data, "must be a table")
    names = [f.name for f in fields(cls)]
    for k in data:
        if k not in names:
            raise SceneError(f"{key}.{k}", data[k], "unknown key; expected one of "
                             + ", ".join(names))
    kwargs = dict(data)
    if cls is Elements and "override" in kwargs:
        ovs = kwargs["override"]
        if not isinstance(ovs, list):
            raise SceneError(f"{key}.override", ovs, "must be an array of tables "
                             "([[elements.override]])")
        kwargs["override"] = tuple(_build(ElementOverride, o, f"{key}.override[{i}]")
                                   for i, o in enumerate(ovs))
    required = [f.name for f in fields(cls)
                if f.default is MISSING and f.default_factory is MISSING]
    for r in required:
        if r not in kwargs:
            raise SceneError(f"{key}.{r}", MISSING_VALUE, "is required")
    try:
        return cls(**kwargs)
    except SceneError as e:
        raise e.under(key) from None


def scene_from_dict(data: dict, name: str = "scene") -> Scene:
    """Build a :class:`Scene` from the dictionary of a parsed TOML scene file."""
    if not isinstance(data, dict):
        raise SceneError("", data, "a scene must be a table")
    known = set(_SECTIONS) | set(_LISTS) | {"materials", "name"}
    for k in data:
        if k not in known:
            raise SceneError(k, data[k], "unknown section; expected one of "
                             + ", ".join(sorted(known)))
    for req in ("grid", "mesh", "materials", "supports"):
        if req not in data:
            raise SceneError(req, MISSING_VALUE, "this section is required")
    kwargs: dict[str, Any] = {}
    for sec, cls in _SECTIONS.items():
        if sec in data:
            kwargs[sec] = _build(cls, data[sec], sec)
    mats = data["materials"]
    if not isinstance(mats, dict):
        raise SceneError("materials", mats, "must be a table of name = { E = ..., nu = ... }")
    kwargs["materials"] = {k: _build(Material, v, f"materials.{k}") for k, v in mats.items()}
    for sec, cls in _LISTS.items():
        items = data.get(sec, [])
        if not isinstance(items, list):
            raise SceneError(sec, items, f"must be an array of tables ([[{sec}]])")
        kwargs[sec] = tuple(_build(cls, it, f"{sec}[{i}]") for i, it in enumerate(items))
    kwargs["name"] = data.get("name", name)
    if not isinstance(kwargs["name"], str):
        raise SceneError("name", kwargs["name"], "must be a string")
    return Scene(**kwargs)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a TOML scene file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise SceneError("<file>", str(path), f"cannot be read ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise SceneError("<file>", str(path), f"is not UTF-8 text (byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError("<file>", str(path), f"is not valid TOML ({e})") from None
    return scene_from_dict(data, name=path.stem)


def scene_to_dict(scene: Scene) -> dict:
    """A TOML-like dictionary of a scene (functions become ``'<function>'``), for summaries."""
    return _plain(scene)
