"""Scene files: TOML in, a validated :class:`~decm_fast.scene.Scene` out, and back."""

from __future__ import annotations

import sys
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .boundary import Interface, Load, Support
from .domain import ElementOverride, Elements, Grid, Inclusion, MeshOptions
from .dynamics import Damping, Dynamics, Probe, TimeFunction
from .fracture import Crack, Fracture
from .masonry import BrickCrack, Masonry
from .materials import Bond, Law, Material
from .options import Analysis, Control, Output, SolverOptions, Steps
from .spec import Scene
from .values import MISSING_VALUE, SceneError, plain

_SECTIONS = {
    "analysis": Analysis,
    "grid": Grid,
    "mesh": MeshOptions,
    "elements": Elements,
    "solver": SolverOptions,
    "output": Output,
    "steps": Steps,
    "fracture": Fracture,
    "dynamics": Dynamics,
}
# the inline tables of a section: key -> (its class, the shape an error shows)
_INLINE = {
    Inclusion: {"bond": (Bond, "{ f_t = ..., f_c = ..., G_F = ... }")},
    Material: {"law": (Law, '{ kind = "effective", strain = [...], stress = [...] }')},
    Load: {"time": (TimeFunction, '{ kind = "step" | "ramp" | "sine" | "table", ... }')},
    Dynamics: {"damping": (Damping, "{ mass = alpha, stiffness = beta }")},
    Steps: {"control": (Control, '{ kind = "opening", increment = ... }')},
    Masonry: {"brick_crack": (BrickCrack, "{ tensile_strength = ..., G_F = ... }")},
}
_LISTS = {"inclusions": Inclusion, "supports": Support, "loads": Load,
          "interfaces": Interface, "cracks": Crack, "probes": Probe}


def build(cls, data, key):
    """An instance of the section class ``cls`` from its TOML table ``data`` at ``key``."""
    if not isinstance(data, dict):
        raise SceneError(key, data, "must be a table")
    names = [f.name for f in fields(cls)]
    for k in data:
        if k not in names:
            raise SceneError(f"{key}.{k}", data[k], "unknown key; expected one of "
                             + ", ".join(names))
    kwargs = dict(data)
    if cls is Elements and "override" in kwargs:
        ovs = kwargs["override"]
        if not isinstance(ovs, list):
            raise SceneError(f"{key}.override", ovs, "must be an array of tables "
                             "([[elements.override]])")
        kwargs["override"] = tuple(build(ElementOverride, o, f"{key}.override[{i}]")
                                   for i, o in enumerate(ovs))
    for name, (sub, shape) in _INLINE.get(cls, {}).items():
        if name in kwargs:
            if not isinstance(kwargs[name], dict):
                raise SceneError(f"{key}.{name}", kwargs[name], f"must be an inline table "
                                 f"{name} = {shape}")
            kwargs[name] = build(sub, kwargs[name], f"{key}.{name}")
    required = [f.name for f in fields(cls)
                if f.default is MISSING and f.default_factory is MISSING]
    for r in required:
        if r not in kwargs:
            raise SceneError(f"{key}.{r}", MISSING_VALUE, "is required")
    try:
        return cls(**kwargs)
    except SceneError as e:
        raise e.under(key) from None


def scene_from_dict(data: dict, name: str = "scene") -> Scene:
    """Build a :class:`~decm_fast.scene.Scene` from a parsed TOML scene file."""
    if not isinstance(data, dict):
        raise SceneError("", data, "a scene must be a table")
    known = set(_SECTIONS) | set(_LISTS) | {"materials", "name", "masonry"}
    for k in data:
        if k not in known:
            raise SceneError(k, data[k], "unknown section; expected one of "
                             + ", ".join(sorted(known)))
    if "masonry" in data and "grid" in data:
        raise SceneError("grid", data["grid"], "comes from [masonry] (the wall's half bricks): "
                         "leave [grid] out")
    # a dynamic run needs no support: the masses hold a free body
    needed = ("mesh", "materials") + (() if "dynamics" in data else ("supports",))
    for req in needed + (() if "masonry" in data else ("grid",)):
        if req not in data:
            raise SceneError(req, MISSING_VALUE, "this section is required")
    kwargs: dict[str, Any] = {}
    for sec, cls in _SECTIONS.items():
        if sec in data:
            kwargs[sec] = build(cls, data[sec], sec)
    mats = data["materials"]
    if not isinstance(mats, dict):
        raise SceneError("materials", mats, "must be a table of name = { E = ..., nu = ... }")
    kwargs["materials"] = {k: build(Material, v, f"materials.{k}") for k, v in mats.items()}
    for sec, cls in _LISTS.items():
        items = data.get(sec, [])
        if not isinstance(items, list):
            raise SceneError(sec, items, f"must be an array of tables ([[{sec}]])")
        kwargs[sec] = tuple(build(cls, it, f"{sec}[{i}]") for i, it in enumerate(items))
    kwargs["name"] = data.get("name", name)
    if not isinstance(kwargs["name"], str):
        raise SceneError("name", kwargs["name"], "must be a string")
    if "masonry" in data:
        return build(Masonry, data["masonry"], "masonry").scene(**kwargs)
    return Scene(**kwargs)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a TOML scene file."""
    if not isinstance(path, (str, Path)):
        raise SceneError("<file>", path, "must be a path (str or pathlib.Path) to a TOML file")
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise SceneError("<file>", str(path), f"cannot be read ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise SceneError("<file>", str(path), f"is not UTF-8 text (byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError("<file>", str(path), f"is not valid TOML ({e})") from None
    except RecursionError:  # the parser recurses once per level of nesting
        raise SceneError("<file>", str(path), "nests arrays or tables too deeply to be a "
                         "scene") from None
    try:
        return scene_from_dict(data, name=path.stem)
    except RecursionError:
        raise SceneError("<file>", str(path), "nests arrays or tables too deeply to be a "
                         "scene") from None


def scene_to_dict(scene: Scene) -> dict:
    """A TOML-like dictionary of a scene, for summaries and files.

    :func:`scene_from_dict` builds it back into an equal scene, except for a body force
    given as a function (written ``'<function>'``). ``None`` values are left out.
    """
    out = plain(scene)
    if scene.grid.size is not None:  # widths and heights follow from size
        del out["grid"]["widths"], out["grid"]["heights"]
    for ld, d in zip(scene.loads, out["loads"]):
        if ld.kind == "platen" or ld.kind == "displacement" and None in ld.value:
            # the free component left out
            d["value"] = {c: v for c, v in zip("xy", ld.value) if v is not None}
    return out
