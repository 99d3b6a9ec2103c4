"""What a run models: the scene's sections as frozen dataclasses, their checks, TOML files,
and the benchmark workloads.

- :mod:`.spec`: the :class:`Scene`, every section together;
- its sections: :mod:`.domain` (grid, mesh, elements, inclusions), :mod:`.materials`
  (materials, laws, bonds), :mod:`.boundary` (supports, loads, interfaces), :mod:`.fracture`
  (crack propagation, initial cracks), :mod:`.options` (analysis, steps, solver, output) and
  :mod:`.dynamics` (explicit runs, time functions, probes);
- :mod:`.checks`, :mod:`.boundary_checks` and :mod:`.analysis_checks`: the cross-checks made
  when a scene is built; :mod:`.values`: the validators and :class:`SceneError`;
  :mod:`.geometry`: the plane geometry of contours;
- :mod:`.toml` (scene files), :mod:`.masonry` (walls), :mod:`.identify` (effective laws from
  compression tests) and :mod:`.workloads` (the benchmark scenes).
"""

from .boundary import Interface, Load, Support
from .domain import ElementOverride, Elements, Grid, Inclusion, MeshOptions
from .dynamics import Damping, Dynamics, Probe, TimeFunction
from .fracture import Crack, Fracture
from .identify import Identification, identify
from .masonry import BrickCrack, Masonry
from .materials import Bond, Law, Material
from .options import Analysis, Control, Output, SolverOptions, Steps
from .spec import Scene
from .toml import load_scene, scene_from_dict, scene_to_dict
from .values import EDGES, METHODS, VOID, SceneError

__all__ = ["EDGES", "METHODS", "VOID", "Analysis", "Bond", "BrickCrack", "Control", "Crack",
           "Damping", "Dynamics", "ElementOverride", "Elements", "Fracture", "Grid",
           "Identification", "Inclusion", "Interface", "Law", "Load", "Masonry", "Material",
           "MeshOptions", "Output", "Probe",
           "Scene", "SceneError", "SolverOptions", "Steps", "Support", "TimeFunction",
           "identify", "load_scene", "scene_from_dict", "scene_to_dict"]
