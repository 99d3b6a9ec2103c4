"""The static load-step driver: ``solve_static(scene) -> Result``.

A scene is meshed, its model built, and its loads applied in steps 1/count ... 1 (the
``constant`` loads in full at every step). A bonded scene solves each step once with the
chosen method; a scene with relaxed twin nodes condenses the structure onto the pairs once
and settles the contact laws at every step (:mod:`decm_fast.contact`). The solver is built
once, through the protocol of :mod:`decm_fast.solvers`, and kept for every step.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np

from ..contact import SETTLES, ContactHistory, PairProblem, PairStates, next_increment, \
    settle_opening, step_record
from ..contact.opening import STALL
from ..errors import SingularMatrixError
from ..mesh import Pairs, Share, block_partition, build_mesh, split_twins
from ..model import Model
from ..output.result import Result
from ..scene import Scene, SolverOptions
from ..solvers import BACKEND, make_solver
from ..solvers.parallel import SerialComm, world
from ..solvers.secant import SecantIteration
from .checkpoint import Checkpoint, Saved
from .cracking import CrackingAnalysis
from .equilibrium import verified
from .records import ContactRun, LoadStep, Run, control_readings
from .resources import check_memory

log = logging.getLogger(__name__)


class PlatenSuperposition:
    """The platens of a linear bonded model by superposition: the field with the platens
    held at zero, plus each platen's unit motion times its amount, the amounts such that
    every platen's reactions sum to its force. The unit motions are solved once."""

    def __init__(self, model: Model):
        self.model = model
        self.units = None  # the fields of the platens' unit motions (n_dofs, platens)
        self.stiffness = None  # the platens' reaction sums under them (platens, platens)

    def add(self, solver, factor: float, loads, prescribed: np.ndarray, u: np.ndarray):
        """The prescribed values and the field with the platens moved into place."""
        m = self.model
        if self.units is None:
            self.units = solver.solve_many(m.platen_field(np.eye(len(m.platens))))
            self.stiffness = m.platen_forces(m.reactions(self.units, None))
        force = np.array([p.force(factor) for p in m.platens])
        held = m.platen_forces(m.reactions(u, loads))
        try:
            w = np.linalg.solve(self.stiffness, force - held)
        except np.linalg.LinAlgError as e:
            raise SingularMatrixError("the platens' motions are not independent: some "
                                      "platen moves a rigid body") from e
        return prescribed + m.platen_field(w), u + self.units @ w


class StaticAnalysis:
    """The load steps of a model, bonded or with contact at the twin ``pairs``."""

    def __init__(self, model: Model, options: SolverOptions, pairs: Pairs | None = None,
                 comm=None, progress=None, checkpoint: Checkpoint | None = None,
                 resume: Saved | None = None):
        """``checkpoint`` keeps the state after every step; ``resume`` (a state it saved)
        continues after its last step."""
        self.model = model
        self.options = options
        self.pairs = pairs if pairs is not None and len(pairs) else None
        self.comm = comm or SerialComm()
        self.progress = progress
        self.checkpoint = checkpoint
        self.resume = resume

    def _save(self, steps, carry=None) -> None:
        if self.checkpoint is not None and self.comm.rank == 0:
            self.checkpoint.save(steps, carry)

    def factors(self) -> list:
        """The load factors of the steps."""
        return list(self.model.scene.steps.load_factors)

    def run(self) -> Run:
        return self._bonded() if self.pairs is None else self._contact()

    def _bonded(self) -> Run:
        model = self.model
        opts = self.options
        steps = [] if self.resume is None else list(self.resume.steps)
        if steps and model.nonlinear:  # the secant state the last step saved left
            model.restore_tables(steps[-1].tables)
        solver = make_solver(model, opts, comm=self.comm, progress=self.progress)
        secant = SecantIteration(solver, opts.secant, opts.tol, opts.max_secant,
                                 self.progress) if model.nonlinear else None
        platens = PlatenSuperposition(model)
        for k, factor in enumerate(self.factors(), start=1):
            if k <= len(steps):  # done before the run was stopped
                continue
            loads, prescribed = model.loads(factor), model.prescribed(factor)
            if secant is None:
                u = solver.solve(loads, prescribed)
                history = solver.history
                if model.platens:
                    prescribed, u = platens.add(solver, factor, loads, prescribed, u)
            else:  # from the previous step's field and secant state
                u = secant.solve(lambda f=factor: model.loads(f), prescribed,
                                 steps[-1].u if steps else None)
                loads = model.loads(factor)  # thermal ones in the final secant state
                history = secant.history
            tables = model.tables()
            steps.append(verified(LoadStep(k, factor, loads, prescribed, u,
                                           history.iterations, tables,
                                           controls=control_readings(model, u, loads, tables)),
                                  model, opts, history))
            self._save(steps)
        return Run(method=solver.name, backend=BACKEND, ranks=solver.comm.size,
                   history=history, steps=steps, factorizations=solver.factorizations,
                   global_factorizations=solver.global_factorizations,
                   timings=dict(solver.timings))

    def _contact(self) -> Run:
        model, opts = self.model, self.options
        t0 = time.perf_counter()
        prob = PairProblem(model, self.pairs, opts, self.comm)
        t1 = time.perf_counter()
        ps = PairStates.at_rest(self.pairs)
        history = ContactHistory(method="contact", tol=opts.tol)
        steps = []
        if self.resume is not None:  # the pairs as the last step saved left them
            steps = list(self.resume.steps)
            ps, history = self.resume.carry
        t_contact = t_field = 0.0
        control = model.scene.steps.control
        if control is not None:
            increment = control.increment
            largest = control.max_increment or increment
        factors = self.factors()
        for k, factor in enumerate(factors, start=1):
            if k <= len(steps):  # done before the run was stopped
                continue
            if control is not None and ps.factor >= 1.0:
                break  # the opening control reached the full load
            tc = time.perf_counter()
            if control is not None:
                taken = settle_opening(prob, ps, k, increment, history, opts.tol,
                                       opts.max_cycles, floor=control.increment / STALL)
                sol, it, factor = taken.solution, taken.iterations, taken.factor
                if taken.advance > 0.0:  # not the elastic step to the first yield
                    increment = next_increment(taken, increment, largest)
            else:
                sol, it = SETTLES[opts.contact](prob, ps, k, factor, history, opts.tol,
                                                opts.max_cycles, model.thickness)
            tf = time.perf_counter()
            # the whole field, with the pair displacements prescribed
            loads = model.loads(factor)
            # zero off the fixed DOFs already; the pairs' and platens' values written in
            prescribed = prob.prescribe(model.prescribed(factor), sol.u)
            u = prob.solver.solve(loads, prescribed)
            t_contact += tf - tc
            t_field += time.perf_counter() - tf
            record = step_record(ps, sol)
            tables = model.tables()
            steps.append(verified(LoadStep(k, factor, loads, prescribed, u, it, tables, record,
                                           controls=control_readings(model, u, loads, tables)),
                                  model, opts, history))
            self._save(steps, (ps, history))
            if self.progress is not None:
                self.progress(k, 0.0)
            log.info("step %d/%d (factor %.3g): %d iterations; %s", k, len(factors), factor, it,
                     ", ".join(f"{v} {n}" for n, v in record.counts.items() if v))
        solver = prob.solver
        contact = ContactRun(pairs=self.pairs, pair_dofs=len(prob.P),
                             condensing_solves=prob.condensing_solves,
                             reduced_factorizations=prob.reduced_factorizations,
                             bordered_iterations=prob.bordered_iterations)
        timings = {"factor": prob.timings["factor"], "condense": prob.timings["condense"],
                   "contact": t_contact, "solve": t_field, "setup": t1 - t0}
        return Run(method=solver.name, backend=BACKEND, ranks=solver.comm.size, history=history,
                   steps=steps, factorizations=solver.factorizations,
                   global_factorizations=solver.global_factorizations, timings=timings,
                   contact=contact)


def solve_static(scene: Scene, progress=None, comm=None, checkpoint: Checkpoint | None = None,
                 resume: bool = False) -> Result:
    """The load steps of a static scene, with its own ``[solver]`` options; a scene with
    cracks (``[fracture]`` or ``[[cracks]]``) grows them in the loop of Fig. 32
    (:mod:`.cracking`). :func:`decm_fast.solve` sends a scene here with its options
    overridden, and says what each argument does.

    Raises
    ------
    SceneError
        When the run would need more memory than the machine has available
        (:mod:`.resources`), or ``resume`` finds no checkpoint of this scene; before any
        work.
    ConvergenceError
        When a solve diverges or runs out of cycles; it carries the history.
    SweepPatternError
        When an element would be unrestrained under the sweep pattern.
    """
    opts = scene.solver
    comm = world() if comm is None else comm
    check_memory(scene)
    saved = checkpoint.load() if resume and checkpoint is not None else None
    if scene.fracture is not None or scene.cracks or secant_beside_interfaces(scene):
        return _cracking(scene, opts, comm, progress, checkpoint, saved)
    t0 = time.perf_counter()
    mesh = build_mesh(scene, share=mesh_share(scene, comm))
    pairs = None
    if scene.relaxed_sides():
        mesh, pairs = split_twins(mesh, scene)
    t1 = time.perf_counter()
    model = Model(scene, mesh)
    t2 = time.perf_counter()
    run = StaticAnalysis(model, opts, pairs, comm, progress, checkpoint, saved).run()
    total = time.perf_counter() - t0
    solver_timings = dict(run.timings)
    # the monolithic solver assembles its global matrix: that counts as assembly
    assemble = t2 - t1 + solver_timings.pop("assemble", 0.0)
    run.timings = {"mesh": t1 - t0, "assemble": assemble, **solver_timings, "total": total}
    result = Result(scene=scene, model=model, run=run)
    if opts.check:
        compare_with_monolithic(result)
    return result


def secant_beside_interfaces(scene: Scene) -> bool:
    """Whether the scene has effective laws beside relaxed interfaces: their secant
    iterations go around the pair solves of the cracking analysis (:mod:`.crack_secant`),
    which then runs with no crack (the contact settles of :class:`StaticAnalysis` take the
    moduli as they are)."""
    return bool(scene.relaxed_sides()) and bool(scene.effective_laws)


def mesh_share(scene: Scene, comm) -> Share | None:
    """On several ranks, the elements this one meshes: its block of the partition the
    solver uses (None on one process, or where the grid has too few elements for the ranks,
    which the solver then reports)."""
    if comm.size < 2:
        return None
    try:
        part = block_partition(scene.grid.rows, scene.grid.cols, comm.size)
    except ValueError:
        return None
    return Share(part == comm.rank, comm)


def compare_with_monolithic(result: Result) -> float | None:
    """Solve ``result``'s model monolithically on the same mesh and store the largest
    difference of the last step's displacements, relative to the reference's largest
    (``Result.reference_error``, and ``timings["check"]``). Returns it; None for a
    monolithic or cracking run, which it leaves alone."""
    run = result.run
    if run.method == "monolithic" or run.cracks is not None:
        return None
    tc = time.perf_counter()
    pairs = None if run.contact is None else run.contact.pairs
    model = result.model
    state = model.tables()
    if model.nonlinear:  # the reference's secant iterations start where the run's did
        model.restore_tables((result.scene.material_table,) * model.n_elements)
    try:
        ref = StaticAnalysis(model, replace(result.scene.solver, method="monolithic"),
                             pairs).run()
    finally:
        model.restore_tables(state)
    u, u_ref = run.last.u, ref.last.u
    run.reference_error = float(np.abs(u - u_ref).max() / max(np.abs(u_ref).max(), 1e-300))
    run.timings["check"] = time.perf_counter() - tc
    log.info("%s vs monolithic on the same mesh: relative difference %.3e", run.method,
             run.reference_error)
    return run.reference_error


def _cracking(scene: Scene, opts: SolverOptions, comm, progress, checkpoint=None,
              saved=None) -> Result:
    """A scene with cracks: the loop of Fig. 32 (:mod:`.cracking`). ``check`` does not
    apply: the tests compare the methods' crack paths run by run."""
    t0 = time.perf_counter()
    run = CrackingAnalysis(scene, opts, comm, progress, checkpoint, saved).run()
    # each step's controls on its own model (a remesh renumbers the nodes)
    run.steps = [replace(st, controls=control_readings(st.model, st.u, st.loads, st.tables))
                 if st.model is not None else st for st in run.steps]
    run.timings["total"] = time.perf_counter() - t0
    return Result(scene=scene, model=run.last.model, run=run)
