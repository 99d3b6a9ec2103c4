"""What a run models: the scene's sections as frozen dataclasses, their checks, TOML files,
and the benchmark workloads."""

from .spec import (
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
    SolverOptions,
    Steps,
    Support,
)
from .toml import load_scene, scene_from_dict, scene_to_dict
from .values import EDGES, METHODS, VOID, SceneError

__all__ = [
    "EDGES",
    "METHODS",
    "VOID",
    "Analysis",
    "ElementOverride",
    "Elements",
    "Grid",
    "Inclusion",
    "Interface",
    "Load",
    "Material",
    "MeshOptions",
    "Output",
    "Scene",
    "SceneError",
    "SolverOptions",
    "Steps",
    "Support",
    "load_scene",
    "scene_from_dict",
    "scene_to_dict",
]
