"""Crack propagation: ``[fracture]`` (how tips grow) and ``[[cracks]]`` (the initial cracks
and notches)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .materials import Material
from .values import (
    COORDINATE,
    ENERGY,
    FRICTION,
    LENGTH,
    MISSING_VALUE,
    SceneError,
    choice,
    flag,
    integer,
    number,
    vector,
)

__all__ = ["Crack", "Fracture"]


DIRECTIONS = ("pole", "hoop", "traction")
VERTEX_STRESSES = ("triangle", "nodal", "split")
LOOSE_PIECES = ("stop", "remove")
FACES = ("free", "cohesive")
SOFTENING = ("linear", "bilinear", "exponential", "hordijk")
FACE_STRENGTHS = ("effective", "leon")
SHEAR_WEIGHT_SPAN = (0.0, 10.0)  # Camacho-Ortiz's beta: 0 (mode I only) to a sliding tenfold
# With cohesive faces the tip radius, when not given, is this many mesh sizes: the stress
# there is read where the process zone ahead of the tip begins, not at an LEFM length (the
# toughness is in the faces, docs/explanation/cracks.md)
COHESIVE_RADIUS = 1.0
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
    the Mohr pole to the tangency point of the critical circle: the paper's rule; the
    default with free faces) or ``"hoop"`` (the largest hoop stress on the circle, a
    generalised MTS); both extend a tip when its most critical circle crosses Leon's
    domain. ``"traction"`` (the default with cohesive faces): MTS with the mode mixity of the
    stress averaged round the tip, its traction on the plane straight ahead (normal for
    K_I, shear for K_II; a closed plane gives no kink); the tip extends when the normal
    stress across the plane straight ahead, at e / 4, e / 2 or e (e = r, at most
    the mesh size), reaches the strength (:mod:`decm_fast.fracture.tips`). ``tip_radius`` (m): r; by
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
    crack's ends (its tips and mouths), nor within half a tip radius of its lines (with
    cohesive faces within ``clearance`` tip radii of its lines too) (0.5 to 10, default 3). ``loose_pieces``: what a piece the cracks cut out
    does when nothing holds it, neither a support nor its closed crack faces: ``"stop"``
    (default: the run raises, naming the piece) or ``"remove"`` (it comes off, as a spall
    does: its nodes are held where they started, so it carries nothing, and the run goes on).
    "Nothing holds it" is the contact settle's verdict, which changes one pair at a time and
    can give it for a piece that a later change would hold (one held by friction): a run
    with ``"remove"`` is then not verified.

    ``faces``: what the crack faces carry while they open, ``"free"`` (default: nothing, as
    before; the tip radius follows from ``G_F``) or ``"cohesive"`` (Hillerborg's fictitious
    crack: the normal traction falls from ``f_t`` to zero along the ``softening`` curve as
    the faces open, the area under it ``G_F``; every crackable material then needs
    ``G_F``, and the tip radius no longer comes from it). ``softening``: ``"linear"``
    (default), ``"bilinear"`` (Petersson), ``"exponential"`` or ``"hordijk"``.
    ``shear_weight``: beta of Camacho and Ortiz's effective opening ``delta = sqrt(w_n^2 +
    beta^2 w_t^2)`` (0 to 10, default 1). ``G_F_II`` (N/m): the cohesive faces' mode II
    energy, the work of their shear traction in pure sliding (default: none, the curve's
    G_F, as Camacho and Ortiz's law has it; given, the faces slide on the same curve shape
    with the opening's sliding part scaled so that the area is G_F_II, and every solve is
    the joints' Newton settle's, which carries a closed face's sliding softening: docs/
    explanation/cracks.md). ``face_strength``: where an intact cohesive face yields,
    ``"effective"`` (default: its effective traction ``sqrt(<t_n>^2 + (s / beta)^2)``,
    ``s`` the shear less Coulomb's ``mu <-t_n>``, reaching ``f_t``) or ``"leon"`` (on
    Leon's parabola, the criterion that starts the crack, each face then taking the shear
    weight that puts its law's strength at the traction it yielded at: no drop as a face
    yields in shear under compression; every solve is then the joints' Newton settle's).
    """

    direction: str | None = None
    tip_radius: float | None = None
    polygon: int = 12
    increment: float | None = None
    max_increments: int = 50
    crack_friction: float = 0.6
    nucleation: bool = True
    vertex_stress: str = "split"
    clearance: float = 3.0
    loose_pieces: str = "stop"
    faces: str = "free"
    softening: str = "linear"
    shear_weight: float = 1.0
    G_F_II: float | None = None
    face_strength: str = "effective"

    def __post_init__(self):
        choice("faces", self.faces, FACES)
        choice("face_strength", self.face_strength, FACE_STRENGTHS)
        if self.leon and not self.cohesive:
            raise SceneError("face_strength", self.face_strength, "needs faces = 'cohesive' "
                             "(free faces have no strength of their own)")
        if self.G_F_II is not None:
            object.__setattr__(self, "G_F_II", number("G_F_II", self.G_F_II, positive=True,
                                                      span=ENERGY, unit=" N/m"))
            if not self.cohesive:
                raise SceneError("G_F_II", self.G_F_II, "needs faces = 'cohesive' (free "
                                 "faces carry no traction to soften in sliding)")
        if self.direction is None:
            object.__setattr__(self, "direction", "traction" if self.cohesive else "pole")
        choice("direction", self.direction, DIRECTIONS)
        choice("softening", self.softening, SOFTENING)
        beta = number("shear_weight", self.shear_weight, nonnegative=True)
        if not SHEAR_WEIGHT_SPAN[0] <= beta <= SHEAR_WEIGHT_SPAN[1]:
            raise SceneError("shear_weight", self.shear_weight, "must be between {:g} and {:g}"
                             " (Camacho-Ortiz's weight of sliding in the effective opening)"
                             .format(*SHEAR_WEIGHT_SPAN))
        object.__setattr__(self, "shear_weight", beta)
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

    @property
    def leon(self) -> bool:
        """Whether the cohesive faces yield on Leon's parabola (``face_strength``)."""
        return self.face_strength == "leon"

    @property
    def cohesive(self) -> bool:
        """Whether the crack faces are cohesive (``faces = "cohesive"``)."""
        return self.faces == "cohesive"

    def radius(self, material: Material, mesh_size: float | None = None) -> float:
        """Tip radius r (m) in ``material``: ``tip_radius`` when given; with cohesive faces
        ``COHESIVE_RADIUS`` times ``mesh_size`` (the toughness is in the faces, the tip
        reads the strength); else ``g^2 l_ch / (2 pi)`` with ``l_ch = E G_F / f_t^2``.

        That last r makes the strength check at r imply the material's toughness:
        ``K = f_t sqrt(2 pi r) / g = sqrt(E G_F)``, independent of the mesh.
        """
        if self.tip_radius is not None:
            return self.tip_radius
        if self.cohesive and mesh_size is not None:
            return COHESIVE_RADIUS * mesh_size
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
    crack friction. ``faces``: with ``[fracture] faces = "cohesive"``, ``"free"`` (default:
    a notch, cut through, traction-free while open) or ``"cohesive"`` (a line where the
    crack is bound to run: intact faces that yield at ``f_t`` and soften like every
    crack's)."""

    start: tuple[float, float]
    end: tuple[float, float]
    friction: float | None = None
    faces: str | None = None  # None: "free"

    def __post_init__(self):
        if self.faces is not None:
            choice("faces", self.faces, FACES)
        for name in ("start", "end"):
            object.__setattr__(self, name, vector(name, getattr(self, name), span=COORDINATE,
                                                  unit=" m"))
        if self.friction is not None:
            object.__setattr__(self, "friction", number("friction", self.friction,
                                                        nonnegative=True, span=FRICTION))

    @property
    def leon(self) -> bool:
        """Whether the cohesive faces yield on Leon's parabola (``face_strength``)."""
        return self.face_strength == "leon"

    @property
    def cohesive(self) -> bool:
        """Whether its faces are cohesive (``faces = "cohesive"``), not a notch's."""
        return self.faces == "cohesive"

    @property
    def length(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])
