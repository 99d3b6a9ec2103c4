"""The scene: what a DECM run models, its sections together, built in Python or read from
TOML.

The sections live in their own modules: :mod:`.domain` (grid, mesh, elements, inclusions),
:mod:`.materials`, :mod:`.boundary` (supports, loads, interfaces), :mod:`.fracture`,
:mod:`.options` (analysis, steps, solver, output) and :mod:`.dynamics`. Every check that can
be made before meshing is made when a :class:`Scene` is built (each section checks itself,
and :mod:`.checks` checks them together), so bad input fails before any work starts. Errors
are :class:`.SceneError`, which names the offending key, as written in the TOML file, and its
value.

Coordinates: element-level geometry (inclusions) uses the element's bottom-left corner as
origin; global positions (point loads, point supports) use the domain's bottom-left corner.
Row 0 is the top row, as in the paper.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace

import numpy as np

from .analysis_checks import check_solver
from .boundary import Interface, Load, Support, selected_sides
from .checks import check_scene, check_types
from .domain import Elements, Grid, Inclusion, MeshOptions
from .dynamics import Dynamics, Probe
from .fracture import Crack, Fracture
from .materials import Material
from .options import Analysis, Output, SolverOptions, Steps
from .values import SceneError

__all__ = ["Scene"]


@dataclass(frozen=True)
class Scene:
    """A complete DECM model. Construction validates everything that does not need a mesh.

    ``fracture`` (a :class:`.Fracture`, ``[fracture]``) turns crack propagation on;
    ``cracks`` (:class:`.Crack`, ``[[cracks]]``) are the initial cracks and notches.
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
        check_types(self, {"grid": Grid, "mesh": MeshOptions, "elements": Elements,
                           "analysis": Analysis, "solver": SolverOptions, "output": Output,
                           "steps": Steps, "supports": Support, "loads": Load,
                           "inclusions": Inclusion, "interfaces": Interface,
                           "materials": Material, "fracture": Fracture, "cracks": Crack,
                           "dynamics": Dynamics, "probes": Probe},
                    optional=("fracture", "dynamics"))
        check_scene(self)

    # names and indices used by the mesh and the results
    @property
    def material_names(self) -> tuple[str, ...]:
        """Material names in index order (``Result.material`` indexes this tuple)."""
        return tuple(self.materials)

    @property
    def material_table(self) -> tuple[Material, ...]:
        """The materials in index order: the table the triangles' material indices point into."""
        return tuple(self.materials[n] for n in self.material_names)

    @property
    def effective_laws(self) -> tuple[str, ...]:
        """The names of the materials that follow an effective law (in index order)."""
        return tuple(n for n, m in self.materials.items()
                     if m.law is not None and m.law.effective)

    def element_material(self, row: int, col: int) -> str:
        name = self.elements.material
        for ov in self.elements.override:
            if (ov.rows is None or row in ov.rows) and (ov.cols is None or col in ov.cols):
                name = ov.material
        return name

    def with_solver(self, **changes) -> Scene:
        """A copy with some solver options changed; ``None`` values are ignored.

        The new options are validated, and so is the scene with them (dynamic relaxation
        solves bonded linear scenes only); errors name the ``solver.`` key.
        """
        changes = {k: v for k, v in changes.items() if v is not None}
        if not changes:
            return self
        try:
            solver = replace(self.solver, **changes)
        except SceneError as e:
            raise e.under("solver") from None
        out = copy.copy(self)
        object.__setattr__(out, "solver", solver)
        # only the cross-checks that read the solver options: the rest stays checked
        # (checking it all again cost a second per solve of a 64 x 64 grid of inclusions)
        check_solver(out)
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

    def relaxed_segments(self) -> tuple[np.ndarray, list]:
        """The relaxed sides as segments ``(k, 2, 2)`` (each from its lower or left end), in
        the order of :meth:`relaxed_sides`, and their keys ``(element a, element b)``."""
        X, Y = self.grid.x_lines(), self.grid.y_lines()
        keys = list(self.relaxed_sides())
        e = np.array(keys, dtype=np.int64).reshape(-1, 2, 2)  # (side, a/b, row/col)
        ra, ca, rb = e[:, 0, 0], e[:, 0, 1], e[:, 1, 0]
        vertical = ra == rb  # between two columns
        seg = np.where(vertical[:, None, None],
                       np.stack([np.column_stack([X[ca + 1], Y[ra + 1]]),
                                 np.column_stack([X[ca + 1], Y[ra]])], axis=1),
                       np.stack([np.column_stack([X[ca], Y[rb]]),
                                 np.column_stack([X[np.minimum(ca + 1, len(X) - 1)], Y[rb]])],
                                axis=1))
        return seg.reshape(-1, 2, 2), keys
