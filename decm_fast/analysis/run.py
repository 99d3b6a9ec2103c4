"""The entry point of a run: :func:`solve` sends a scene to its analysis, the explicit
dynamics of :mod:`.dynamics` for a scene with ``[dynamics]``, the static load steps of
:mod:`.static` (which grow cracks by :mod:`.cracking`) for any other."""

from __future__ import annotations

from ..output.dynamic import DynamicResult
from ..output.result import Result
from ..scene import Scene, SceneError
from .checkpoint import Checkpoint
from .dynamics import simulate
from .static import solve_static


def solve(scene: Scene, method: str | None = None, tol: float | None = None,
          max_cycles: int | None = None, check: bool | None = None, progress=None,
          comm=None, checkpoint: Checkpoint | None = None,
          resume: bool = False) -> Result | DynamicResult:
    """Solve a scene. A scene with ``[dynamics]`` is run in time instead
    (:func:`~.dynamics.simulate`, a :class:`~decm_fast.output.DynamicResult`; ``method``,
    ``tol``, ``max_cycles``, ``check``, ``comm`` and the checkpoint do not apply to it).

    Parameters
    ----------
    scene
        The model, from :func:`decm_fast.load_scene` or built in Python.
    method, tol, max_cycles, check
        Override the scene's ``[solver]`` options. ``check = True`` (every method but
        ``monolithic``) also solves monolithically on the same mesh and stores the relative
        difference (:func:`~.static.compare_with_monolithic`); by default it does not.
        Every step's field is verified in any case (:mod:`.equilibrium`).
    progress
        Optional callable ``progress(iteration, gap)``, called after every outer cycle or CG
        iteration (bonded scenes) or every load step (contact).
    comm
        Communicator for ``decm-fast`` on several processes; by default MPI's world when
        started by ``mpiexec``, else one process. Every rank returns the whole result.
    checkpoint, resume
        A :class:`~.checkpoint.Checkpoint` keeps the state after every load step;
        ``resume`` continues from the one it holds (which must be of this scene).

    Raises
    ------
    SceneError
        For bad options, before any work.
    ConvergenceError
        When a solve diverges or runs out of cycles; it carries the history.
    SweepPatternError
        When an element would be unrestrained under the sweep pattern.
    """
    if not isinstance(scene, Scene):
        raise SceneError("scene", scene, "must be a Scene (from decm_fast.load_scene, or built "
                         "from decm_fast.Scene)")
    if scene.dynamics is not None:  # an explicit run: the static solver options do not apply
        return simulate(scene, progress=progress)
    scene = scene.with_solver(method=method, tol=tol, max_cycles=max_cycles, check=check)
    return solve_static(scene, progress, comm, checkpoint, resume)
