"""What a run models: the scene's sections as frozen dataclasses, their checks, TOML files,
and the benchmark workloads."""

from . import spec
from .identify import Identification, identify
from .masonry import Masonry
from .spec import *  # noqa: F403 - the sections, listed in spec.__all__
from .toml import load_scene, scene_from_dict, scene_to_dict
from .values import EDGES, METHODS, VOID, SceneError

__all__ = [*spec.__all__, "EDGES", "METHODS", "VOID", "Identification", "Masonry", "SceneError",
           "identify", "load_scene", "scene_from_dict", "scene_to_dict"]
