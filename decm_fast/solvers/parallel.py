"""Processes: the paper's "arrays of arrays" (end of Section 3.1) over MPI.

Each rank owns a rectangular block of discrete elements
(:func:`decm_fast.mesh.block_partition`). Twin-node values shared between blocks are summed
by point-to-point exchanges with the neighbouring ranks only; the Krylov method uses global
reductions (dot products, and the small coarse problem). The same solver code runs on one
process through :class:`SerialComm`.

MPI is used when the process was started by ``mpiexec`` with more than one rank (and
mpi4py is installed: ``pip install 'decm_fast[mpi]'``).
"""

from __future__ import annotations

import logging
import os

import numpy as np

from .. import threads

log = logging.getLogger(__name__)


class SerialComm:
    """One process: every exchange and reduction is the identity."""

    rank = 0
    size = 1

    def allreduce(self, x):
        return x

    def bcast(self, x):
        return x

    def allgather(self, x):
        return [x]

    def exchange(self, sends: dict) -> dict:  # pragma: no cover - no neighbours
        return {}

    def barrier(self):
        pass


class MPIComm:
    """mpi4py's communicator behind the same small interface."""

    def __init__(self, comm):
        from mpi4py import MPI

        self._MPI = MPI
        self.comm = comm
        self.rank = comm.Get_rank()
        self.size = comm.Get_size()

    def allreduce(self, x):
        if isinstance(x, np.ndarray):
            out = np.empty_like(x)
            self.comm.Allreduce(np.ascontiguousarray(x), out, op=self._MPI.SUM)
            return out
        return self.comm.allreduce(x, op=self._MPI.SUM)

    def bcast(self, x):
        return self.comm.bcast(x, root=0)

    def allgather(self, x):
        return self.comm.allgather(x)

    def exchange(self, sends: dict) -> dict:
        """Send ``sends[q]`` (float arrays) to each neighbour q and receive theirs."""
        reqs, recv = [], {}
        for q, buf in sends.items():
            recv[q] = np.empty_like(buf)
            reqs.append(self.comm.Irecv(recv[q], source=q, tag=17))
        for q, buf in sends.items():
            reqs.append(self.comm.Isend(np.ascontiguousarray(buf), dest=q, tag=17))
        self._MPI.Request.Waitall(reqs)
        return recv

    def barrier(self):
        self.comm.Barrier()


def launched_by_mpiexec() -> bool:
    """Whether this process is one of several MPI ranks (MPICH/Hydra or Open MPI)."""
    for key in ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "MPI_LOCALNRANKS"):
        try:
            if int(os.environ.get(key, "1")) > 1:
                return True
        except ValueError:  # pragma: no cover
            pass
    return False


def world():
    """The communicator of this run: MPI's world when started by mpiexec, else serial."""
    if not launched_by_mpiexec():
        return SerialComm()
    try:
        from mpi4py import MPI
    except ImportError as err:
        raise RuntimeError("started by mpiexec with several ranks, but mpi4py is not "
                           "installed: pip install 'decm_fast[mpi]'") from err
    if MPI.COMM_WORLD.Get_size() <= 1:
        return SerialComm()
    share_cores(MPI.COMM_WORLD)
    return MPIComm(MPI.COMM_WORLD)


THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")
_limits = None  # the BLAS limit, kept alive for the life of the process


def share_cores(comm) -> None:
    """Give each rank on a node its share of the cores, once per process.

    Every rank would otherwise start as many BLAS, Numba and pool threads as the node has
    cores, and the oversubscribed threads spin against each other: two ranks on two cores ran
    a contact scene 40 times slower. A thread count the user set (OMP_NUM_THREADS,
    OPENBLAS_NUM_THREADS or NUMBA_NUM_THREADS) is left alone."""
    global _limits
    if threads.shared() is not None or any(k in os.environ for k in THREAD_VARIABLES):
        return
    from mpi4py import MPI

    local = comm.Split_type(MPI.COMM_TYPE_SHARED)
    cores = threads.cpu_count()
    on_node = local.Get_size()
    local.Free()
    threads.share(max(1, cores // on_node))
    n = threads.cpu_count()
    from threadpoolctl import threadpool_limits

    _limits = threadpool_limits(limits=n)
    import numba

    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    if comm.Get_rank() == 0:
        log.info("%d ranks on this node share its %d cores: %d thread(s) each (set "
                 "OMP_NUM_THREADS to choose)", on_node, cores, n)

