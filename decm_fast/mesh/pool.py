"""Meshing work spread over forked processes.

Triangle holds the GIL while it meshes, and the Python around each call (contours, sizing,
side points) holds it too, so threads cannot mesh distinct elements at the same time: a grid
of 1,024 distinct elements took 3.7 s on one core. Forked processes can. They inherit the
scene and the sizing functions (closures, which could not be pickled), and send back only
the results, plain arrays. The results are the same objects, in the same order, as a serial
loop gives: each task is computed by the same function on the same inputs.

Forking is skipped where it would be unsafe or pointless: too few tasks to repay starting
the processes, one usable core, a platform without ``fork``, a process that is itself a
daemon (a pool worker cannot start children), and an MPI rank (each rank is a process on
its own core already).
"""

from __future__ import annotations

import logging
import multiprocessing
import os

log = logging.getLogger(__name__)

# Tasks per process below which the work stays in the calling process (starting a process
# and sending its results back costs some 20 ms; a distinct element takes 2-4 ms).
MIN_TASKS = 32
# The environment variables by which MPI launchers tell a process it is one of several.
MPI_SIZE_VARIABLES = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "MPI_LOCALNRANKS")

_work = None  # the task function of the running map, inherited by the forked processes


def _run(i: int):
    return _work(i)


def processes_for(n_tasks: int) -> int:
    """How many processes :func:`map_tasks` uses for ``n_tasks`` tasks (1: the caller's)."""
    if any(os.environ.get(v, "1") not in ("", "1") for v in MPI_SIZE_VARIABLES):
        return 1
    if "fork" not in multiprocessing.get_all_start_methods():
        return 1
    if multiprocessing.current_process().daemon:
        return 1
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else \
        (os.cpu_count() or 1)
    return max(1, min(cores, n_tasks // MIN_TASKS))


def map_tasks(work, n_tasks: int) -> list:
    """``[work(i) for i in range(n_tasks)]``, in forked processes where that pays.

    ``work`` may be any callable (a closure over the scene): the processes inherit it.
    An exception in a task is raised here, as the serial loop would raise it.
    """
    k = processes_for(n_tasks)
    if k < 2:
        return [work(i) for i in range(n_tasks)]
    global _work
    _work = work
    try:
        with multiprocessing.get_context("fork").Pool(k) as pool:
            out = pool.map(_run, range(n_tasks), chunksize=max(1, n_tasks // (16 * k)))
    finally:
        _work = None
    log.debug("%d tasks in %d processes", n_tasks, k)
    return out
