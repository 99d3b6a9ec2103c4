"""decm_fast: the Discrete Element Cell Method (DECM) for 2D composite continua.

A grid of rectangular discrete elements, each meshed and factorized once, coupled through
twin nodes by the paper's stabilisation cycles::

    import decm_fast
    scene = decm_fast.load_scene("scenes/paper_3x3_inclusions.toml")
    result = decm_fast.solve(scene)            # method="decm" | "monolithic"
    result.write("out/demo")                   # result.vtu, summary.json, PNG figures
"""

import logging

from .errors import ConvergenceError, SweepPatternError
from .factor import BACKEND as FACTORIZATION_BACKEND
from .result import Result
from .scene import (
    Analysis,
    ElementOverride,
    Elements,
    Grid,
    Inclusion,
    Interface,
    Load,
    Material,
    MeshOptions,
    Output,
    Scene,
    SceneError,
    SolverOptions,
    Steps,
    Support,
    load_scene,
    scene_from_dict,
)
from .solve import solve

logging.getLogger(__name__).addHandler(logging.NullHandler())

__version__ = "0.1.0"

__all__ = [
    "FACTORIZATION_BACKEND",
    "Analysis",
    "ConvergenceError",
    "ElementOverride",
    "Elements",
    "Grid",
    "Inclusion",
    "Interface",
    "Load",
    "Material",
    "MeshOptions",
    "Output",
    "Result",
    "Scene",
    "SceneError",
    "SolverOptions",
    "Steps",
    "Support",
    "SweepPatternError",
    "load_scene",
    "scene_from_dict",
    "shipped_scene",
    "solve",
]


def shipped_scene(name: str):
    """Path of a scene shipped with the package (``scenes/NAME.toml`` in the repository)."""
    from importlib.resources import files

    path = files("decm_fast.scenes") / f"{name}.toml"
    if not path.is_file():
        names = sorted(p.name[:-5] for p in files("decm_fast.scenes").iterdir()
                       if p.name.endswith(".toml"))
        raise SceneError("scene", name, "no such shipped scene; available: " + ", ".join(names))
    return path
