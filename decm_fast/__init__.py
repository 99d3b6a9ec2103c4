"""decm_fast: the Discrete Element Cell Method (DECM) for 2D composite continua.

A grid of rectangular discrete elements, each meshed and factorized once, coupled through
twin nodes by the paper's stabilisation cycles::

    import decm_fast
    scene = decm_fast.load_scene("scenes/paper_3x3_inclusions.toml")
    result = decm_fast.solve(scene)            # method="decm" | "decm-fast" | ...
    result.write("out/demo")                   # result.vtu, summary.json, PNG figures

The package follows the flow of a run: :mod:`.scene` (what is modelled) -> :mod:`.mesh`
(the discrete elements and their twin nodes) -> :mod:`.model` (stiffness, materials,
loads) -> :mod:`.solvers` (the methods, one protocol) and :mod:`.contact` -> :mod:`.analysis`
(the load steps) -> :mod:`.output` (results, files, figures).
"""

import logging
from importlib.util import find_spec as _find_spec

# An installed decm_fast holds ``kernels`` and ``scenes`` inside it (pyproject.toml maps the
# repository's top-level folders there). A source checkout that was never installed lacks
# them: say how to install rather than fail on the first kernel import. (Putting the
# repository on the package's path instead made every top-level folder, bench/ and tests/
# too, importable as decm_fast.bench and decm_fast.tests.)
if _find_spec(f"{__name__}.kernels") is None:
    raise ImportError("decm_fast.kernels is missing: this is a source checkout that was never "
                      "installed. Install it with 'bash scripts/setup.sh' (or "
                      "'pip install -e .') from the repository's root")

from .analysis import StaticAnalysis, simulate, solve  # noqa: E402
from .errors import (  # noqa: E402
    ConvergenceError,
    DecmError,
    Failure,
    MeshError,
    SingularMatrixError,
    SweepPatternError,
    UnsupportedError,
)
from .output import DynamicResult, Result  # noqa: E402
from .scene import (  # noqa: E402
    Analysis,
    Bond,
    Crack,
    Damping,
    Dynamics,
    ElementOverride,
    Elements,
    Fracture,
    Grid,
    Identification,
    Inclusion,
    Interface,
    Law,
    Load,
    BrickCrack,
    Control,
    Masonry,
    Material,
    MeshOptions,
    Output,
    Probe,
    Scene,
    SceneError,
    SolverOptions,
    Steps,
    Support,
    TimeFunction,
    identify,
    load_scene,
    scene_from_dict,
)
from .solvers import BACKEND as FACTORIZATION_BACKEND  # noqa: E402
from .solvers import SOLVERS, Solver, make_solver  # noqa: E402

logging.getLogger(__name__).addHandler(logging.NullHandler())

__version__ = "0.1.0"

__all__ = [
    "FACTORIZATION_BACKEND",
    "SOLVERS",
    "Analysis",
    "Bond",
    "ConvergenceError",
    "DecmError",
    "Crack",
    "Damping",
    "DynamicResult",
    "Dynamics",
    "ElementOverride",
    "Elements",
    "Failure",
    "Fracture",
    "Grid",
    "Identification",
    "Inclusion",
    "Interface",
    "Law",
    "Load",
    "BrickCrack",
    "Control",
    "Masonry",
    "Material",
    "MeshOptions",
    "Output",
    "Probe",
    "Result",
    "Scene",
    "SceneError",
    "SingularMatrixError",
    "Solver",
    "SolverOptions",
    "StaticAnalysis",
    "Steps",
    "Support",
    "TimeFunction",
    "UnsupportedError",
    "MeshError",
    "SweepPatternError",
    "identify",
    "load_scene",
    "make_solver",
    "scene_from_dict",
    "shipped_scene",
    "simulate",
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
