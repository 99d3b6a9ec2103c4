"""A running-bond masonry wall as a grid of discrete elements (``[masonry]`` in a scene
file, :class:`Masonry` in Python).

Each element is half a brick, its joints folded into it: ``(length + joint) / 2`` wide and
``height + joint`` tall. Every bed joint (a horizontal side between two courses, and between
the courses and the beams) is a joint; in course k (from the bottom, whole bricks from the
left end in even courses, a half brick first in odd ones) the vertical side right of column
c is a head joint where ``c + k`` is odd, and the inside of a brick where it is even. The
joints follow one law (an :class:`~.boundary.Interface` kind, its friction and strengths: a
``cohesive`` joint with ``cohesion`` is the Mohr-Coulomb masonry joint; with ``G_F`` and
``G_F_II`` it softens, Lourenco & Rots' joint). ``brick_crack`` (a :class:`BrickCrack`)
makes the inside of every brick a potential crack, as Lourenco and Rots modelled the
Eindhoven walls: a vertical interface at mid-length that softens in tension. Optional beams of
``beam`` height and ``beam_material`` run along the bottom and the top, bonded within
themselves and jointed to the wall.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .boundary import Interface
from .domain import ElementOverride, Elements, Grid
from .spec import Scene
from .values import SceneError, choice, integer, number, string

BONDS = ("running",)


@dataclass(frozen=True)
class BrickCrack:
    """The potential vertical crack in the middle of each brick (Lourenco & Rots 1997): the
    side between a brick's two half-brick elements is a softening interface, rigid until
    its normal tension reaches ``tensile_strength`` (Pa), then opening along the
    ``softening`` curve (default Lourenco-Rots' exponential) with ``G_F`` (N/m); with
    ``stiffness = {normal, shear}`` (N/m^3) it is elastic before that (Lourenco and Rots
    gave their potential brick cracks a high dummy stiffness). Its shear
    has no strength surface: a brick cracks in tension (mode I), and the crack's two sides
    keep their shear stiffness as they open (shear retention; the brick cracks of the
    walls open across a diagonal strut, where shear on the crack is small)."""

    tensile_strength: float
    G_F: float
    softening: str | None = None
    stiffness: dict | tuple | None = None

    def interface(self, sides) -> Interface:
        v = self.stiffness
        return Interface(kind="cohesive", sides=tuple(sides),
                         tensile_strength=self.tensile_strength, G_F=self.G_F,
                         softening=self.softening,
                         stiffness={"normal": v[0], "shear": v[1]}
                         if isinstance(v, tuple) and len(v) == 2 else v)


@dataclass(frozen=True)
class Masonry:
    """A running-bond wall (module docstring). ``brick``: length and height (m); ``length``:
    bricks per course, a multiple of one half; the joint law's keys as an interface's."""

    brick: tuple[float, float]
    courses: int
    length: float
    joint: float = 0.0
    bond: str = "running"
    beam: float = 0.0
    beam_material: str | None = None
    kind: str = "cohesive"
    friction: float = 0.0
    tensile_strength: float | None = None
    shear_strength: float | None = None
    cohesion: float | None = None
    G_F: float | None = None
    G_F_II: float | None = None
    residual_friction: float | None = None
    stiffness: dict | tuple | None = None
    softening: str | None = None
    brick_crack: BrickCrack | None = None

    def __post_init__(self):
        b = self.brick
        if isinstance(b, (str, bytes)) or not hasattr(b, "__len__") or len(b) != 2:
            raise SceneError("brick", b, "must be [length, height] in m")
        object.__setattr__(self, "brick", tuple(number("brick", v, positive=True, unit=" m")
                                                for v in b))
        object.__setattr__(self, "courses", integer("courses", self.courses, positive=True))
        half = 2 * number("length", self.length, positive=True)
        if abs(half - round(half)) > 1e-9:
            raise SceneError("length", self.length, "must be a whole number of half bricks "
                             "(a multiple of 0.5)")
        object.__setattr__(self, "joint", number("joint", self.joint, nonnegative=True,
                                                 unit=" m"))
        choice("bond", self.bond, BONDS)
        object.__setattr__(self, "beam", number("beam", self.beam, nonnegative=True,
                                                unit=" m"))
        if (self.beam > 0) != (self.beam_material is not None):
            raise SceneError("beam_material", self.beam_material,
                             "and beam (> 0) go together: the beams need both")
        if self.beam_material is not None:
            string("beam_material", self.beam_material)
        law = self.joint_law(between="rows")  # the interface's own checks, named by key
        object.__setattr__(self, "stiffness", law.stiffness)
        if self.brick_crack is not None:
            if not isinstance(self.brick_crack, BrickCrack):
                raise SceneError("brick_crack", self.brick_crack, "must be a BrickCrack "
                                 "(in a scene file: brick_crack = { tensile_strength = ..., "
                                 "G_F = ... })")
            try:
                self.brick_crack.interface(sides=[((0, 0), (0, 1))])
            except SceneError as e:
                raise e.under("brick_crack") from None

    @property
    def columns(self) -> int:
        return round(2 * self.length)

    @property
    def rows(self) -> int:
        return self.courses + (2 if self.beam > 0 else 0)

    def joint_law(self, **where) -> Interface:
        return Interface(kind=self.kind, friction=self.friction,
                         tensile_strength=self.tensile_strength,
                         shear_strength=self.shear_strength, cohesion=self.cohesion,
                         G_F=self.G_F, G_F_II=self.G_F_II,
                         residual_friction=self.residual_friction,
                         stiffness=self._stiffness_table(), softening=self.softening, **where)

    def _stiffness_table(self):
        """The joint stiffness as the interface takes it (a table), from a table or the
        checked (normal, shear) pair."""
        v = self.stiffness
        if isinstance(v, tuple) and len(v) == 2:
            return {"normal": v[0], "shear": v[1]}
        return v

    def grid(self) -> Grid:
        """Half bricks, top row first (as every grid's)."""
        w = 0.5 * (self.brick[0] + self.joint)
        h = self.brick[1] + self.joint
        heights = [h] * self.courses
        if self.beam > 0:
            heights = [self.beam] + heights + [self.beam]
        return Grid(rows=self.rows, cols=self.columns, widths=[w] * self.columns,
                    heights=heights)

    def interfaces(self) -> tuple[Interface, ...]:
        """The bed joints (every side between two rows of the wall and its beams) and the
        head joints, one interface each."""
        top = 1 if self.beam > 0 else 0  # the grid row of the top course
        bed_rows = tuple(range(self.rows - 1)) if self.beam > 0 else \
            tuple(range(self.courses - 1))
        heads, insides = [], []
        for r in range(top, top + self.courses):
            k = top + self.courses - 1 - r  # the course, from the bottom
            for c in range(self.columns - 1):
                (heads if (c + k) % 2 else insides).append(((r, c), (r, c + 1)))
        out = []
        if bed_rows:
            out.append(self.joint_law(between="rows", rows=bed_rows))
        if heads:
            out.append(self.joint_law(sides=tuple(heads)))
        if self.brick_crack is not None and insides:
            out.append(self.brick_crack.interface(insides))
        return tuple(out)

    def overrides(self) -> tuple[ElementOverride, ...]:
        if self.beam == 0:
            return ()
        return (ElementOverride(material=self.beam_material, rows=(0, self.rows - 1)),)

    def scene(self, **kwargs) -> Scene:
        """A :class:`~.spec.Scene` of this wall: its grid, its joints before any other
        ``interfaces`` (the last match wins) and its beams' material before any other
        ``elements`` override; the other keys as a scene's."""
        if "grid" in kwargs:
            raise SceneError("grid", kwargs["grid"], "comes from the masonry wall: leave it "
                             "out")
        if self.beam_material is not None and \
                self.beam_material not in kwargs.get("materials", {}):
            raise SceneError("masonry.beam_material", self.beam_material,
                             "names no material of [materials]")
        elements = kwargs.pop("elements", Elements())
        elements = replace(elements, override=self.overrides() + tuple(elements.override))
        interfaces = self.interfaces() + tuple(kwargs.pop("interfaces", ()))
        return Scene(grid=self.grid(), elements=elements, interfaces=interfaces, **kwargs)
