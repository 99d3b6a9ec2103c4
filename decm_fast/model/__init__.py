"""The model a run solves: assembly, materials, loads and supports of the discrete elements."""

from .assembly import stiffness
from .loads import Loads, global_load
from .materials import constitutive, imposed_strain
from .model import Model

__all__ = ["Loads", "Model", "constitutive", "global_load", "imposed_strain",
           "stiffness"]
