"""The effective law of a material from a uniaxial compression test (the paper's Section 2.3).

The test gives, at each instant, the average stress ``sigma_bar = N / A_n`` (Eq. 6), the
average strain and the micro-seismic velocity ratio ``V / V0``. From them, per row:

- the damage ``D = 1 - V / V0`` (Eq. 3),
- the resisting area ratio ``A_res / A_n = 1 - D`` (Eq. 4),
- the effective stress ``sigma_eff = N / A_res = sigma_bar / (1 - D)`` (Eq. 5).

Effective strain: the paper leaves its identification to its ref. [71] (Ferretti, Int. J.
Fract. 126, 2004). Here it is Lemaitre's strain equivalence: the damaged material under
``sigma_bar`` deforms as the undamaged one under ``sigma_eff``, so the effective strain is
the measured average strain.

The CSV file has a header row naming three columns, in any order: ``sigma_bar`` (Pa,
compression positive), ``strain`` (compression positive; ``eps_bar`` and ``average_strain``
are accepted for it) and ``V/V0``. Other columns are ignored. Lines starting with ``#`` and
blank lines are skipped. Rows are numbered as a user counts them: row 1 is the first data
row after the header, and comment and blank lines are not counted (an error message also
gives the file's line). A first row at strain 0 must have ``sigma_bar = 0`` and
``V/V0 = 1``; otherwise the law starts at the point (0, 0) that :func:`identify` adds.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .materials import MAX_LAW_POINTS, STRAIN, Law
from .values import MODULUS, SceneError

__all__ = ["COLUMNS", "Flaw", "Identification", "identify"]

# the three columns, and the other names a column may go by
COLUMNS = ("sigma_bar", "strain", "V/V0")
ALIASES = {"eps_bar": "strain", "average_strain": "strain"}
FILE = "<file>"  # the key of an error about the file as a whole
RULE = ("effective strain = average strain (Lemaitre's strain equivalence; the paper "
        "leaves it to its ref. [71])")
# as Law's check: a secant modulus may not grow by more than rounding
SECANT_SLACK = 1e-12


@dataclass(frozen=True)
class Flaw:
    """A point where the identified law is not one that :class:`~.materials.Law` accepts.

    ``row``: the data row (1 = the first after the header), ``strain`` and ``stress`` its
    point of the effective law, ``problem``: ``"stress does not rise"`` (the law is not
    strictly increasing there) or ``"secant modulus grows"``.
    """

    row: int
    strain: float
    stress: float
    problem: str


@dataclass(frozen=True, eq=False)
class Identification:
    """An effective law identified from a uniaxial compression test (see :func:`identify`).

    The arrays hold one entry per point of the law, from (0, 0): ``row`` its data row
    (0 for the origin that :func:`identify` added), ``strain`` (= the effective strain),
    ``sigma_bar`` (Pa), ``damage`` ``D``, ``area_ratio`` ``A_res / A_n`` and ``sigma_eff``
    (Pa). ``E`` is the slope of the first segment (Pa), ``flaws`` the points where the law
    is not strictly increasing or where its secant modulus grows (none: :meth:`law` works).
    ``source`` names the file (its name only) or ``"<rows>"``.
    """

    source: str
    row: np.ndarray
    strain: np.ndarray
    sigma_bar: np.ndarray
    damage: np.ndarray
    area_ratio: np.ndarray
    sigma_eff: np.ndarray
    E: float
    flaws: tuple[Flaw, ...]

    @property
    def monotone(self) -> bool:
        """Whether the law is one that :class:`~.materials.Law` accepts."""
        return not self.flaws

    @property
    def peak_average(self) -> tuple[float, float]:
        """The average strength: the largest ``sigma_bar`` (Pa) and its strain."""
        i = int(np.argmax(self.sigma_bar))
        return float(self.sigma_bar[i]), float(self.strain[i])

    @property
    def peak_effective(self) -> tuple[float, float]:
        """The largest ``sigma_eff`` (Pa) and its strain."""
        i = int(np.argmax(self.sigma_eff))
        return float(self.sigma_eff[i]), float(self.strain[i])

    def law(self) -> Law:
        """The effective law, or a :class:`SceneError` naming the first flawed row."""
        if self.flaws:
            f = self.flaws[0]
            before = int(np.searchsorted(self.strain, f.strain)) - 1
            if f.problem == "stress does not rise":
                why = (f"is not above {self.sigma_eff[before]:.6g} Pa (the point before): "
                       "the effective law is not strictly increasing there")
            else:
                why = (f"gives the secant modulus {f.stress / f.strain:.6g} Pa, above "
                       f"{self.sigma_eff[before] / self.strain[before]:.6g} Pa at the point "
                       "before: the effective law's secant modulus grows there")
            more = f" ({len(self.flaws)} flawed rows in all)" if len(self.flaws) > 1 else ""
            raise SceneError(f"row {f.row}, sigma_eff", f.stress,
                             f"sigma_eff = sigma_bar / (V/V0) at strain {f.strain:.6g} {why}; "
                             f"check the columns sigma_bar and V/V0 of row {f.row}{more}")
        return Law(kind="effective", strain=tuple(float(x) for x in self.strain),
                   stress=tuple(float(x) for x in self.sigma_eff))

    def to_toml(self, name: str) -> str:
        """A ``[materials.NAME]`` table with ``E`` and ``law`` (floats exact, by ``repr``)."""
        law = self.law()
        if not name or not all(c.isascii() and (c.isalnum() or c in "_-") for c in name):
            raise SceneError("name", name, "must be a bare TOML key (letters, digits, _ and -)")
        strain = ", ".join(repr(x) for x in law.strain)
        stress = ", ".join(repr(x) for x in law.stress)
        return "\n".join([
            f"# Effective law identified by decm identify from {self.source} "
            f"({len(law.strain)} points).",
            "# D = 1 - V/V0 (Eq. 3), A_res/A_n = 1 - D (Eq. 4), sigma_eff = sigma_bar / (1 - D) "
            "(Eqs. 5-6).",
            f"# {RULE[0].upper()}{RULE[1:]}.",
            f"# E = {self.E:.6g} Pa: the slope of the law's first segment.",
            "# nu is not identified by a uniaxial compression test: give it in this table",
            "# (or paste the two lines E and law into a [materials] table that has it).",
            f"[materials.{name}]",
            f"E = {self.E!r}",
            f'law = {{ kind = "effective", strain = [{strain}], stress = [{stress}] }}',
            "",
        ])


def identify(path_or_rows: str | os.PathLike | Iterable[Sequence]) -> Identification:
    """The effective law of a uniaxial compression test.

    ``path_or_rows``: a CSV file (see the module docstring), or its rows: first the header
    (the column names), then the data rows (numbers or strings). A bad file or cell raises
    :class:`SceneError` whose key names the row and the column (``"row 7, V/V0"``) or
    ``"<file>"``; a law that is not monotone does not: its points are in ``flaws``.
    """
    if isinstance(path_or_rows, (str, os.PathLike)):
        source, lines = Path(path_or_rows).name, _read_lines(path_or_rows)
    else:
        source, lines = "<rows>", [(None, list(r)) for r in path_or_rows]
    if not lines:
        raise SceneError(FILE, source, "is empty: it needs a header row naming the columns "
                         + ", ".join(COLUMNS))
    where = _columns(lines[0][1])
    data = lines[1:]
    if len(data) < 2:
        raise SceneError(FILE, source, f"has {len(data)} data row(s): an identification "
                         "needs at least 2")
    if len(data) >= MAX_LAW_POINTS:
        raise SceneError(FILE, source, f"has {len(data):,} data rows: a law holds at most "
                         f"{MAX_LAW_POINTS:,} points")
    table = np.array([[_cell(r, line, cells, where[c], c) for c in COLUMNS]
                      for r, (line, cells) in enumerate(data, start=1)])
    sigma_bar, strain, ratio = table.T
    row = np.arange(1, len(data) + 1)
    _check(row, data, strain, sigma_bar, ratio)
    if strain[0] > 0.0:  # the law starts at (0, 0)
        row, strain = np.r_[0, row], np.r_[0.0, strain]
        sigma_bar, ratio = np.r_[0.0, sigma_bar], np.r_[1.0, ratio]
    damage = 1.0 - ratio
    area_ratio = 1.0 - damage
    sigma_eff = sigma_bar / area_ratio
    for r, s, v in zip(row, sigma_eff, ratio):
        if s > MODULUS[1]:
            raise SceneError(f"row {r}, V/V0", float(v), f"makes sigma_eff = sigma_bar / "
                             f"(V/V0) = {s:.6g} Pa, above {MODULUS[1]:g} Pa")
    arrays = [row, strain, sigma_bar, damage, area_ratio, sigma_eff]
    for a in arrays:
        a.setflags(write=False)
    return Identification(source, *arrays, E=float(sigma_eff[1] / strain[1]),
                          flaws=_flaws(row, strain, sigma_eff))


def _read_lines(path) -> list[tuple[int, list[str]]]:
    """The file's header and data rows as (line number, cells), comments and blanks left out."""
    try:
        text = Path(path).read_bytes().decode("utf-8-sig")
    except FileNotFoundError:
        raise SceneError(FILE, str(path), "no such file") from None
    except IsADirectoryError:
        raise SceneError(FILE, str(path), "is a folder, not a CSV file") from None
    except UnicodeDecodeError as e:
        raise SceneError(FILE, str(path), f"is not UTF-8 text (byte {e.start})") from None
    except OSError as e:
        raise SceneError(FILE, str(path), f"cannot be read ({e.strerror})") from None
    out = []
    for number, line in enumerate(text.splitlines(), start=1):
        if line.strip() and not line.lstrip().startswith("#"):
            out.append((number, next(csv.reader([line]))))
    return out


def _columns(header: Sequence) -> dict[str, int]:
    """The index of each column in the header row."""
    names = [ALIASES.get(str(h).strip(), str(h).strip()) for h in header]
    found = [str(h).strip() for h in header]
    where = {}
    for c in COLUMNS:
        hits = [i for i, n in enumerate(names) if n == c]
        if not hits:
            raise SceneError(c, found, "is missing: the header row must name the columns "
                             + ", ".join(COLUMNS) + " (in any order)")
        if len(hits) > 1:
            raise SceneError(c, found, "is named twice in the header row")
        where[c] = hits[0]
    return where


def _cell(row: int, line: int | None, cells: Sequence, index: int, column: str) -> float:
    """The finite number in a cell."""
    key = f"row {row}, {column}"
    at = "" if line is None else f" (line {line} of the file)"
    if index >= len(cells):
        raise SceneError(key, f"{len(cells)} cells", f"is missing: the row is too short{at}")
    value = cells[index]
    if isinstance(value, str):
        text = value.strip()
        try:
            x = float(text) if text and "_" not in text else None
        except ValueError:
            x = None
    elif isinstance(value, (int, float, np.integer, np.floating)) and \
            not isinstance(value, bool):
        x = float(value)
    else:
        x = None
    if x is None:
        raise SceneError(key, value, f"must be a number{at}")
    if not math.isfinite(x):
        raise SceneError(key, value, f"must be finite{at}")
    return x


def _check(row, data, strain, sigma_bar, ratio) -> None:
    """Each value within its range, the strains strictly increasing, a first row at 0 at rest."""
    for i, r in enumerate(row):
        line = data[i][0]
        at = "" if line is None else f" (line {line} of the file)"
        for column, x in (("strain", strain[i]), ("sigma_bar", sigma_bar[i])):
            if x < 0:
                raise SceneError(f"row {r}, {column}", x, "must not be negative (compression "
                                 f"is positive){at}")
        if strain[i] > STRAIN[1] or 0 < strain[i] < STRAIN[0]:
            raise SceneError(f"row {r}, strain", strain[i], f"must be 0 or between "
                             f"{STRAIN[0]:g} and {STRAIN[1]:g}{at}")
        if sigma_bar[i] > MODULUS[1] or 0 < sigma_bar[i] < MODULUS[0]:
            raise SceneError(f"row {r}, sigma_bar", sigma_bar[i], f"must be 0 or between "
                             f"{MODULUS[0]:g} and {MODULUS[1]:g} Pa{at}")
        if ratio[i] > 1:
            raise SceneError(f"row {r}, V/V0", ratio[i], "is above 1: D = 1 - V/V0 would be "
                             f"negative (the velocity exceeds the initial one V0){at}")
        if ratio[i] <= 0:
            raise SceneError(f"row {r}, V/V0", ratio[i], "must be positive: D = 1 - V/V0 "
                             f"would be 1 or more (nothing of the section bears the load){at}")
        if i and not strain[i] > strain[i - 1]:
            raise SceneError(f"row {r}, strain", strain[i], f"must exceed the strain of row "
                             f"{r - 1} ({strain[i - 1]:g}): the strains increase strictly{at}")
    if strain[0] == 0.0:
        line = data[0][0]
        at = "" if line is None else f" (line {line} of the file)"
        for column, x, rest in (("sigma_bar", sigma_bar[0], 0.0), ("V/V0", ratio[0], 1.0)):
            if x != rest:
                raise SceneError(f"row 1, {column}", x, f"must be {rest:g} at strain 0: the "
                                 f"law starts at (0, 0) with no damage{at}")


def _flaws(row, strain, sigma_eff) -> tuple[Flaw, ...]:
    """The points where the stress does not rise or the secant modulus grows (as Law checks)."""
    out = []
    for i in range(1, len(strain)):
        problem = None
        if not sigma_eff[i] > sigma_eff[i - 1]:
            problem = "stress does not rise"
        elif i > 1 and sigma_eff[i] * strain[i - 1] > \
                sigma_eff[i - 1] * strain[i] * (1 + SECANT_SLACK):
            problem = "secant modulus grows"
        if problem:
            out.append(Flaw(int(row[i]), float(strain[i]), float(sigma_eff[i]), problem))
    return tuple(out)
