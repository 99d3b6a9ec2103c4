"""Threads of this process: how many to use, and the one pool that runs work on them.

The kernels, CHOLMOD and BLAS release the GIL, so independent pieces of work (element
stiffnesses, factorizations of distinct elements, chunks of condensed loads) run in
parallel threads. One pool lives for the process: the contact condensation hands it work
hundreds of times, and starting threads each time cost as much as the work.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

_POOL: ThreadPoolExecutor | None = None
_CONTROLLER = None  # threadpoolctl's view of the BLAS libraries, found once
_POOL_SIZE = 0
_PREFIX = "decm_fast"
_share: int | None = None  # threads per MPI rank, once ranks share a node's cores


def cpu_count() -> int:
    """Cores this process may use: its CPU affinity, or its share of the node's cores when
    several MPI ranks run on it (see :func:`share`)."""
    if _share is not None:
        return _share
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def share(threads: int | None) -> None:
    """Use ``threads`` threads from now on (set once per process by the MPI start-up);
    None: all the process's cores again."""
    global _share
    _share = None if threads is None else max(1, int(threads))


def shared() -> int | None:
    """The thread count set by :func:`share`, or None when the process uses all its cores."""
    return _share


def map_threads(func, items, min_items: int = 2) -> list:
    """``[func(x) for x in items]``, on the process's thread pool when there are at least
    ``min_items`` items and more than one core.

    The items must be independent: each call writes only its own results, so the outcome
    does not depend on which thread runs which. Called from inside the pool, it runs in the
    calling thread (a pool thread waiting for queued work behind it would deadlock)."""
    global _POOL, _POOL_SIZE
    items = list(items)
    workers = min(cpu_count(), len(items))
    if workers <= 1 or len(items) < min_items \
            or threading.current_thread().name.startswith(_PREFIX):
        return [func(x) for x in items]
    if _POOL is None or _POOL_SIZE != cpu_count():
        if _POOL is not None:
            _POOL.shutdown(wait=True)
        _POOL_SIZE = cpu_count()
        _POOL = ThreadPoolExecutor(_POOL_SIZE, thread_name_prefix=_PREFIX)
    return list(_POOL.map(func, items))


def one_blas_thread():
    """A context in which BLAS runs single-threaded (the substructured solvers' many small
    products). threadpoolctl finds the loaded libraries once, at the first call: finding
    them at every call cost 1.5 ms, a twentieth of a crack increment's solve."""
    global _CONTROLLER
    if _CONTROLLER is None:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api="blas")


class kernel_threads:
    """A context in which the parallel kernels use ``n`` threads (at least 1, at most the
    process's cores). Small models run their many short kernels in one thread: a parallel
    region's start costs more than their work (an explicit step of 700 DOFs: 1.2 ms on two
    threads beside a busy core). The kernels' results do not depend on it."""

    def __init__(self, n: int):
        self.n = max(1, min(int(n), cpu_count()))

    def __enter__(self):
        import numba

        self.before = numba.get_num_threads()
        numba.set_num_threads(min(self.n, numba.config.NUMBA_NUM_THREADS))
        return self

    def __exit__(self, *exc):
        import numba

        numba.set_num_threads(self.before)
        return False
