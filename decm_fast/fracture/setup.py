"""What a cracking run reads from its scene once: the strengths, the tip radius r and the
increment, the direction rule and its tip polygon, the nucleation scan's clearance, the
bonded contours, what becomes of a piece nothing holds, and the grid's lines (where a
crack crosses from one discrete element into the next).

A scene with ``[[cracks]]`` but no ``[fracture]`` meshes its initial cracks' faces and grows
nothing: every material then never cracks, and r is only the size the crack faces are
meshed at.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scene import Scene
from .contours import ContourPath, contour_paths
from .cracks import CrackSet, seed_crack
from .leon import NEVER_CRACKS, leon_a


@dataclass(frozen=True)
class FractureSetup:
    """The fracture data of a scene: per material the tensile strength ``f_t``
    (``NEVER_CRACKS`` where it never cracks) and Leon's ``a`` (nan there), the tip radius
    and the increment length (m), the direction ``rule`` with the tip polygon's ``sides``
    and ``vertex_stress`` reading, the nucleation scan (``nucleation``, whether it runs;
    ``clearance``, in tip radii, around crack ends), whether a piece no support holds comes
    off (``remove_loose``), the most increments of one step, the bonded contours, the
    domain's extent and the interior grid lines."""

    f_t: np.ndarray
    a: np.ndarray
    radius: float
    increment: float
    rule: str
    sides: int
    vertex_stress: str
    nucleation: bool
    clearance: float
    remove_loose: bool
    max_increments: int
    contours: tuple[ContourPath, ...]
    extent: tuple[float, float]
    lines_x: np.ndarray
    lines_y: np.ndarray
    # crack faces cohesive (``[fracture] faces = "cohesive"``): their field at a tip is smooth
    cohesive: bool = False
    # how far ahead of a cohesive tip its onset reads the stress (m): the tip radius, at most
    # the mesh size (None: the radius)
    reach: float | None = None

    @classmethod
    def of(cls, scene: Scene) -> FractureSetup:
        """The fracture data of ``scene``."""
        fr = scene.fracture
        f_t = np.array([m.f_t if m.crackable and fr is not None else NEVER_CRACKS
                        for m in scene.material_table])
        a = np.array([leon_a(m.f_t, m.f_c) if m.crackable else math.nan
                      for m in scene.material_table])
        crackable = [m for m in scene.material_table if m.crackable]
        if fr is not None and crackable:
            radius = min(fr.radius(m, scene.mesh.size) for m in crackable)
            increment = fr.step(radius)
        elif fr is not None:  # only inclusion bonds crack: the scene gives r
            radius = fr.tip_radius
            increment = fr.step(radius)
        else:  # initial cracks only: the faces are meshed, nothing grows
            lengths = [c.length for c in scene.cracks]
            radius = min(scene.mesh.size, 0.2 * min(lengths)) if lengths else 0.0
            increment = 0.0
        g = scene.grid
        return cls(
            f_t=f_t, a=a, radius=radius, increment=increment,
            rule=fr.direction if fr is not None else "pole",
            sides=fr.polygon if fr is not None else 12,
            vertex_stress=fr.vertex_stress if fr is not None else "split",
            nucleation=fr is not None and fr.nucleation,
            # no crack starts within this many tip radii of a crack's ends (its tips, and
            # its mouths on a surface): the tip polygons judge the material there, and the
            # field is singular there (:meth:`.nucleation.Nucleation.away`)
            clearance=fr.clearance if fr is not None else 3.0,
            remove_loose=fr is not None and fr.loose_pieces == "remove",
            max_increments=fr.max_increments if fr is not None else 0,
            # the bonded inclusion contours, along which a crack may detach an inclusion
            contours=tuple(contour_paths(scene)) if fr is not None else (),
            extent=g.extent, lines_x=g.x_lines()[1:-1], lines_y=g.y_lines()[1:-1],
            cohesive=fr is not None and fr.cohesive,
            # the strength is reached where the stress ahead of the tip does, which the mesh
            # resolves, whatever the tip radius (the direction's disc): read at r, a tip
            # lagged by a fraction of r (Petersson's beam: r = 20 mm peaked 5% above 5 mm)
            reach=min(radius, scene.mesh.size) if fr is not None and fr.cohesive else None)

    @property
    def tol(self) -> float:
        """Lengths below this are round-off (m): 1e-9 of the domain's larger side."""
        return 1e-9 * max(self.extent)

    def initial_cracks(self, scene: Scene) -> CrackSet:
        """The scene's initial cracks, nothing grown yet."""
        # h = r / 10 within 1.2 r of every tip: the polygon's vertices then sample the field
        # some ten triangles from the tip (at r / 5 the mode I kinks scatter by +-5 deg), and
        # the crack faces behind at r
        return CrackSet([seed_crack(c.start, c.end, "initial", 0, self.extent, self.tol)
                         for c in scene.cracks], self.extent, self.radius / 10,
                        1.2 * self.radius, self.radius)
