"""Refusing a run the machine cannot hold, before any work.

The scene checks bound the mesh by a fixed node limit; what fits below it depends on the
method and on the machine. A mesh just under the limit, solved monolithically, asks for
tens of GB and ended in ``MemoryError`` after minutes of meshing. So before meshing,
:func:`check_memory` estimates the run's peak memory from the node estimate of the scene
checks and the bytes per DOF measured on the 64 x 64 benchmark grids (2.3-2.6M DOFs, peak
resident set above the import baseline, each in a fresh process):

- monolithic: 1,240 bytes per DOF (random 2,878 MB, periodic 3,270 MB), growing with the
  logarithm of the size as the factor's fill does;
- the decm methods: 125 bytes per DOF where every element shares its type (periodic, 324
  MB), 560 where every element is distinct (random, 1,292 MB), in proportion between
  (measured 2026-12-18, with the edge averages in the coarse space).

A run whose estimate exceeds the memory the machine has available is refused with a
:class:`~decm_fast.scene.SceneError` naming the mesh size.
"""

from __future__ import annotations

import math
import os

from ..scene import Scene, SceneError
from ..scene.checks import node_estimate

MONOLITHIC_BYTES = 1240.0  # per DOF, at the calibration size
SHARED_BYTES = 125.0  # per DOF, decm methods, every element of one type
DISTINCT_BYTES = 560.0  # per DOF, decm methods, every element distinct
CALIBRATION_DOFS = 2.3e6


def distinct_fraction(scene: Scene) -> float:
    """The share of the elements that are meshed and factorized on their own, from the
    scene alone: those an inclusion names (an inclusion on ``"all"`` elements is shared),
    or at least one per distinct size and material."""
    g = scene.grid
    named = set()
    for inc in scene.inclusions:
        if inc.elements != "all":
            named.update(map(tuple, inc.elements))
    kinds = len(set(g.widths)) * len(set(g.heights)) * (1 + len(scene.elements.override))
    return min(1.0, max(len(named), kinds) / g.n_elements)


def memory_estimate(scene: Scene) -> tuple[float, float]:
    """The run's estimated peak memory (bytes) and its DOFs."""
    dofs = 2.0 * sum(node_estimate(scene))
    if scene.solver.method == "monolithic":
        per = MONOLITHIC_BYTES * max(1.0, math.log(dofs) / math.log(CALIBRATION_DOFS))
    else:
        per = SHARED_BYTES + (DISTINCT_BYTES - SHARED_BYTES) * distinct_fraction(scene)
    return dofs * per, dofs


def available_memory() -> float:
    """The memory (bytes) the machine has available now: ``MemAvailable`` of
    ``/proc/meminfo``, else the physical memory."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def check_memory(scene: Scene, available: float | None = None) -> None:
    """Refuse the run when its estimated peak memory exceeds ``available`` (default: what
    the machine has available)."""
    need, dofs = memory_estimate(scene)
    if scene.solver.check and scene.solver.method != "monolithic":
        # the comparison solves monolithically too, after the run (its memory freed)
        need = max(need, memory_estimate(scene.with_solver(method="monolithic"))[0])
    have = available_memory() if available is None else available
    if need <= have:
        return
    matrix, contours = node_estimate(scene)
    key = "size" if matrix >= contours else "inclusion_size"
    hint = "" if scene.solver.method != "monolithic" else " or method = \"decm-fast\""
    raise SceneError(f"mesh.{key}", getattr(scene.mesh, key),
                     f"would need about {need / 1e9:.3g} GB for about {dofs:.3g} DOFs with "
                     f"{scene.solver.method}, and this machine has {have / 1e9:.3g} GB "
                     f"available: use a larger size{hint}")
