"""The grid of discrete elements shared among processes: rectangular blocks, one per MPI
rank, and the meshing work of each."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Share(NamedTuple):
    """The meshing work of one of several processes: ``mine`` says per element (flat
    index) whether this process meshes it; ``comm`` gathers what the others meshed (any
    object with ``allgather``, as :mod:`decm_fast.solvers.parallel` has)."""

    mine: np.ndarray
    comm: object


def block_partition(rows: int, cols: int, size: int) -> np.ndarray:
    """Rank of each element (flat ``row * cols + col``): a px x py grid of element blocks
    with the shortest block boundaries (the least twin-node traffic)."""
    if size > rows * cols:
        raise ValueError(f"{size} ranks for {rows * cols} discrete elements: use at most one "
                         "rank per element")
    best = None
    for py in range(1, size + 1):
        if size % py:
            continue
        px = size // py
        if py > rows or px > cols:
            continue
        cut = (py - 1) * cols + (px - 1) * rows  # twin sides cut by the blocks
        if best is None or cut < best[0]:
            best = (cut, px, py)
    if best is None:
        raise ValueError(f"{size} ranks cannot tile a {rows} x {cols} grid; choose a rank "
                         "count that factors into at most rows x cols blocks")
    _, px, py = best
    # balanced blocks: every block gets floor or ceil of rows / py rows (and so for columns)
    r = (np.arange(rows)[:, None] * py) // rows
    c = (np.arange(cols)[None, :] * px) // cols
    return (r * px + c).ravel()
