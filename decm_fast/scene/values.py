"""Scene errors and the small validators every scene section uses.

Each validator raises :class:`SceneError` naming the key, as written in the TOML file, and
the value it was given.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import numpy as np

from ..errors import DecmError

# the scene's vocabulary
EDGES = ("bottom", "top", "left", "right")
VOID = "void"  # the material of a hole
METHODS = ("decm", "decm-fast", "decm-direct", "monolithic", "dynamic-relaxation")


class SceneError(DecmError, ValueError):
    """A scene key has a bad value. ``key`` is the dotted TOML path, ``value`` what was given."""

    def __init__(self, key: str, value: Any, message: str):
        self.key = key
        self.value = value
        self.message = message
        super().__init__(f"{key} = {show(value)}: {message}")

    def __reduce__(self):
        # rebuilt from its three parts (a meshing process sends it back to the caller)
        return type(self), (self.key, self.value, self.message)

    def under(self, prefix: str) -> SceneError:
        """The same error with ``prefix`` put in front of the key."""
        key = f"{prefix}.{self.key}" if self.key and not self.key.startswith("[") else (
            f"{prefix}{self.key}")
        return SceneError(key, self.value, self.message)


class Missing:
    """The value shown for a required key that was not given."""

    def __repr__(self):
        return "(missing)"


MISSING_VALUE = Missing()


def plain(value: Any) -> Any:
    """Dataclasses to dicts, tuples to lists, numpy scalars to numbers: what TOML shows."""
    if callable(value) and not hasattr(value, "__dataclass_fields__"):
        return "<function>"
    if hasattr(value, "__dataclass_fields__"):
        return {f.name: plain(getattr(value, f.name)) for f in fields(value)
                if getattr(value, f.name) is not None}
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()] if value.ndim else value.item()
    if isinstance(value, np.generic):
        return value.item()
    return value


def show(value: Any) -> str:
    """A value as an error message quotes it: TOML-like, at most 160 characters."""
    shown = plain(value)
    text = shown if isinstance(shown, str) and shown == "<function>" else repr(shown)
    return text if len(text) <= 160 else text[:157] + "..."


# Physical ranges of the scene's quantities (|value| within [least, most], or 0 where zero
# is allowed). Outside them the arithmetic under- or overflows somewhere downstream (Triangle
# crashed on a 1e-160 m element; E, loads or thickness at 1e308 gave inf and NaN), and no
# model of a continuum lives there: lengths from a nanometre to a thousand kilometres,
# moduli and strengths from a millipascal to 1e15 Pa, forces and tractions up to 1e15.
LENGTH = (1e-9, 1e6)  # m: sizes
COORDINATE = (0.0, 1e6)  # m: positions (zero allowed)
MODULUS = (1e-3, 1e15)  # Pa: E, strengths
LOAD = (0.0, 1e15)  # N, Pa, N/m^3: forces, tractions, body forces
DISPLACEMENT = (0.0, 1e3)  # m, imposed
TEMPERATURE = (0.0, 1e5)  # K, a change
FRICTION = (0.0, 1e3)
ENERGY = (1e-9, 1e9)  # N/m, G_F
EXPANSION = (0.0, 1.0)  # 1/K


def number(key, value, *, positive=False, nonnegative=False, lo=None, hi=None,
           span=None, unit="") -> float:
    """A finite real number, optionally bounded; ``span = (least, most)``: its magnitude
    within those (zero allowed where it is not ``positive`` and least is 0 or not)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise SceneError(key, value, "must be a number")
    x = float(value)
    if not math.isfinite(x):
        raise SceneError(key, value, "must be finite")
    if positive and x <= 0:
        raise SceneError(key, value, "must be positive")
    if nonnegative and x < 0:
        raise SceneError(key, value, "must not be negative")
    if lo is not None and not x > lo:
        raise SceneError(key, value, f"must be greater than {lo}")
    if hi is not None and not x < hi:
        raise SceneError(key, value, f"must be less than {hi}")
    if span is not None:
        least, most = span
        if abs(x) > most or (x != 0 or positive) and abs(x) < least:
            where = f"between {least:g} and {most:g}{unit}" if least else \
                f"at most {most:g}{unit} in magnitude"
            raise SceneError(key, value, f"must be {where} (the physical range of the "
                             "quantity: outside it the arithmetic fails)")
    return x


def integer(key, value, *, positive=False) -> int:
    """An integer (a bool is not one)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise SceneError(key, value, "must be an integer")
    if positive and value <= 0:
        raise SceneError(key, value, "must be a positive integer")
    return int(value)


def vector(key, value, n=2, **kw) -> tuple[float, ...]:
    """A list of ``n`` numbers, each checked as :func:`number` with ``kw``."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != n:
        raise SceneError(key, value, f"must be a list of {n} numbers")
    try:
        return tuple(number(key, v, **kw) for v in value)
    except SceneError as e:
        if "physical range" in e.message:  # the range, not the kind, is what is wrong
            raise SceneError(key, value, e.message) from None
        raise SceneError(key, value, f"must be a list of {n} finite numbers"
                         + (" > 0" if kw.get("positive") else "")) from None


def choice(key, value, choices) -> str:
    """One of the given strings."""
    if not isinstance(value, str) or value not in choices:
        raise SceneError(key, value, "must be one of " + ", ".join(repr(c) for c in choices))
    return value


def string(key, value) -> str:
    """A non-empty string."""
    if not isinstance(value, str) or not value:
        raise SceneError(key, value, "must be a non-empty string")
    return value


def flag(key, value) -> bool:
    """A TOML boolean."""
    if not isinstance(value, bool):
        raise SceneError(key, value, "must be true or false")
    return value


def positive_list(key, value, span=None, unit="") -> tuple[float, ...]:
    """A non-empty list of positive numbers (each within ``span``, as :func:`number`)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) == 0:
        raise SceneError(key, value, "must be a non-empty list of positive numbers")
    out = []
    for v in value:
        try:
            out.append(number(key, v, positive=True, span=span, unit=unit))
        except SceneError as e:
            if "physical range" in e.message:
                raise SceneError(key, value, e.message) from None
            raise SceneError(key, value, "must be a non-empty list of positive numbers") from None
    return tuple(out)


def indices(key, value, upper: int | None = None) -> tuple[int, ...] | None:
    """A non-empty list of integer indices (``None`` stays ``None``), each in
    ``0 .. upper - 1`` when ``upper`` is given."""
    if value is None:
        return None
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__") or len(value) == 0 \
            or any(isinstance(i, bool) or not isinstance(i, (int, np.integer)) for i in value):
        raise SceneError(key, value, "must be a non-empty list of integer indices")
    out = tuple(int(i) for i in value)
    if upper is not None:
        for i in out:
            if not 0 <= i < upper:
                raise SceneError(key, list(value), f"index {i} is outside 0..{upper - 1}")
    return out
