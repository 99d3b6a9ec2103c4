"""``solve(scene) -> Result``: mesh, assemble, then the paper's stabilisation or the reference."""

from __future__ import annotations

import logging
import time

import numpy as np

from . import parallel
from .assembly import build_model
from .contact import solve_contact
from .factor import BACKEND
from .fast import solve_decm_fast
from .interfaces import split_twins
from .mesh import build_mesh
from .monolithic import solve_monolithic
from .result import Result
from .scene import Scene, interface_sides
from .stabilisation import solve_decm

log = logging.getLogger(__name__)


def solve(scene: Scene, method: str | None = None, tol: float | None = None,
          max_cycles: int | None = None, check: bool | None = None, progress=None,
          comm=None) -> Result:
    """Solve a scene.

    Parameters
    ----------
    scene
        The model, from :func:`decm_fast.load_scene` or built in Python.
    method, tol, max_cycles, check
        Override the scene's ``[solver]`` options. ``check`` (decm only) also solves
        monolithically on the same mesh and stores the relative difference.
    progress
        Optional callable ``progress(cycle, gap)``, called after every outer cycle.
    comm
        Communicator for ``decm-fast`` on several processes; by default MPI's world when
        started by ``mpiexec``, else one process. Every rank returns the whole result.

    Raises
    ------
    SceneError
        For bad options, before any work.
    ConvergenceError
        When the stabilisation diverges or runs out of cycles; it carries the history.
    SweepPatternError
        When an element would be unrestrained under the sweep pattern.
    """
    scene = scene.with_solver(method=method, tol=tol, max_cycles=max_cycles, check=check)
    opts = scene.solver
    comm = parallel.world() if comm is None else comm
    if comm.size > 1 and opts.method != "decm-fast":
        if comm.rank == 0:
            log.warning("only decm-fast is distributed over MPI ranks; %s runs whole on each "
                        "of the %d ranks", opts.method, comm.size)
        comm = parallel.SerialComm()
    t0 = time.perf_counter()
    gm = build_mesh(scene)
    relaxed = bool(interface_sides(scene))
    if relaxed:
        gm, pairs = split_twins(gm, scene)
    t1 = time.perf_counter()
    model = build_model(scene, gm)
    t2 = time.perf_counter()
    timings = {"mesh": t1 - t0, "assemble": t2 - t1}
    history = twins = None
    reference_error = None
    sweep_edge = None
    contact = None
    if relaxed:
        u, info = solve_contact(model, pairs, opts.method, opts.tol, scene.inner_tol,
                                opts.max_cycles, progress, comm)
        history = info["history"]
        prob = info["problem"]
        contact = {"pairs": pairs, "steps": info["steps"], "fields": info["fields"],
                   "records": info["pairs"], "pair_dofs": len(prob.P),
                   "condensing_solves": prob.condensing_solves,
                   "reduced_factorizations": prob.reduced_factorizations,
                   "bordered_iterations": prob.bordered_iterations}
        info["factorizations"] = getattr(info["solver"], "factorizations", None) or 1
        timings.update(info["timings"])
        if opts.check and opts.method != "monolithic":
            tc = time.perf_counter()
            ref, _ = solve_contact(model, pairs, "monolithic", opts.tol, scene.inner_tol,
                                   opts.max_cycles)
            reference_error = float(np.abs(u - ref).max() / max(np.abs(ref).max(), 1e-300))
            timings["check"] = time.perf_counter() - tc
        reactions = None
    elif opts.method == "monolithic":
        u, info = solve_monolithic(model)
        timings["assemble"] += info["timings"]["assemble"]
        reactions = info["reactions"]
    else:
        if opts.method == "decm":
            u, info = solve_decm(model, opts.tol, scene.inner_tol, opts.max_cycles, progress)
            history, twins, sweep_edge = info["history"], info["twins"], info["sweep_edge"]
        else:
            direct = opts.method == "decm-direct"
            u, info = solve_decm_fast(model, opts.tol, opts.max_cycles, progress, direct=direct,
                                      comm=comm)
            history = None if direct else info["history"]
        reactions = None  # computed by the Result when asked for
        if opts.check:
            tc = time.perf_counter()
            u_ref, _ = solve_monolithic(model)
            reference_error = float(np.abs(u - u_ref).max() / max(np.abs(u_ref).max(), 1e-300))
            timings["check"] = time.perf_counter() - tc
            log.info("%s vs monolithic on the same mesh: relative difference %.3e",
                     opts.method, reference_error)
    timings["factor"] = info["timings"]["factor"]
    timings["solve"] = info["timings"]["solve"]
    timings["total"] = time.perf_counter() - t0 - timings.get("check", 0.0)
    return Result(
        scene=scene, model=model, method=opts.method, u=u, _reactions=reactions,
        history=history, twins=twins, timings=timings, reference_error=reference_error,
        factorizations=info["factorizations"], sweep_edge=sweep_edge, backend=BACKEND,
        ranks=info.get("ranks", 1), contact=contact)
