"""Explicit dynamics on the Cell Method's time complex (Section 4 of the paper, Eqs. 7-9).

Displacements live at the primal instants ``t_n = n tau``; velocities and momenta at the
dual instants ``t_(n+1/2)``, half a step later (Eqs. 7-8: ``v = (u(n+1) - u(n)) / tau``,
``p = m v``); the forces at a primal instant change the momentum (Eq. 9: ``T + F = (p(n+1/2)
- p(n-1/2)) / tau``). With the lumped masses ``m`` (:mod:`decm_fast.model.inertia`) and
Rayleigh damping ``C = alpha M + beta K``, one step is

    f_int = K u(n)                                       (element by element, no matrix)
    m (v(n+1/2) - v(n-1/2)) / tau = f_ext(t_n) - f_int - alpha m (v(n+1/2) + v(n-1/2)) / 2
                                    - beta K v(n-1/2)
    u(n+1) = u(n) + tau v(n+1/2)

``K v(n-1/2) = (K u(n) - K u(n-1)) / tau``, so the stiffness damping costs no product. The
held DOFs (supports, displacement control) take ``v = (u_p(t_(n+1)) - u(n)) / tau``. The
twin pairs' impulses (contact, ties: :mod:`decm_fast.contact.explicit`) then correct the
velocities before ``u(n+1)``.

**Energy.** The leapfrog conserves ``H_n = 1/2 v(n+1/2)' M v(n+1/2) + 1/2 u(n+1)' K u(n)``
exactly (kinetic energy at a dual instant, strain energy as the product of two consecutive
primal instants): for any forces ``F`` on the DOFs, ``H_n - H_(n-1) = F . du`` with ``du =
(u(n+1) - u(n-1)) / 2``. So every step books the work of the external forces, of what holds
the held DOFs, of the contact impulses and of the damping over ``du``, and the balance
``H_n - H_(-1) - works`` is a round-off check of the whole step (a run whose balance fails
raises). Undamped and unloaded, ``H`` is constant to round-off; the energy at the primal
instants, ``1/2 v'Mv + 1/2 u'Ku`` with ``v`` the mean of the two dual velocities, differs
from it by ``O((omega tau)^2)`` of the modes excited.

**Stability** is ``tau <= 2 / omega_max`` (:func:`decm_fast.model.inertia.stable_step`);
a run whose kinetic energy leaves every bound the energy put in allows (or that meets a
value that is not finite) raises ``ConvergenceError`` with the history.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from .. import kernels
from ..contact.explicit import PairImpulses
from ..errors import ConvergenceError, Failure
from ..mesh import build_mesh, split_twins
from ..model import Model
from ..model.forces import ElementForces
from ..model.inertia import (
    SAFETY,
    StableStep,
    nodal_masses,
    omega_bound,
    stable_step,
    triangle_densities,
)
from ..output.dynamic import DynamicResult
from ..scene import Scene, SceneError
from ..threads import cpu_count, kernel_threads, one_blas_thread
from .dynamic_records import DynamicHistory, DynamicRun, Frame, ProbePoint, ProbeRecord

log = logging.getLogger(__name__)

FRAMES = 100  # frames of a run by default, at most (output_every = steps / FRAMES, up)
MAX_FRAME_VALUES = 60_000_000  # displacement and velocity values all frames may hold
# the balance's residual, of the largest energy term, beyond which a step is wrong
BALANCE_TOL = 1e-8
# models below this many DOFs step in one thread (kernel_threads)
PARALLEL_DOFS = 40_000
# the kinetic energy beyond this many times every energy the run was given: diverged (a
# stable step bounds it by 1 / (1 - (omega tau / 2)^2), 5.3 at 0.9 of the stable step)
DIVERGENCE = 1e3


def locate_probes(scene: Scene, mesh) -> tuple:
    """Each probe's triangle and barycentric weights on the merged mesh; a probe in no
    triangle (a hole) is a scene error naming it."""
    out = []
    pts, tri = mesh.points, mesh.triangles
    for i, p in enumerate(scene.probes):
        x = np.asarray(p.at, dtype=float)
        h = 1e-9 * max(scene.grid.extent)
        cand = mesh.triangles_near(x - h, x + h)
        a, b, c = pts[tri[cand, 0]], pts[tri[cand, 1]], pts[tri[cand, 2]]
        det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        l1 = ((x[0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (x[1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / det
        l2 = ((b[:, 0] - a[:, 0]) * (x[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (x[0] - a[:, 0])) / det
        w = np.column_stack([1.0 - l1 - l2, l1, l2])
        inside = np.flatnonzero((w >= -1e-9).all(axis=1))
        if not len(inside):
            raise SceneError(f"probes[{i}].at", list(p.at), "lies in no element's material "
                             "(a hole)")
        k = inside[np.argmax(w[inside].min(axis=1))]
        t = int(cand[k])
        out.append(ProbePoint(p.name or f"p{i}", tuple(p.at), t, tri[t].copy(),
                              np.clip(w[k], 0.0, 1.0) / np.clip(w[k], 0.0, 1.0).sum()))
    return tuple(out)


class LoadHistory:
    """The loads of a dynamic run as groups that share a time function: ``f_ext(t) = sum
    g_k(t) F_k`` and the prescribed displacements ``u_p(t) = sum g_k(t) P_k``. A load
    without a time function acts in full from t = 0."""

    def __init__(self, model):
        self.n = model.n_dofs
        groups: dict = {}
        for ld in model.scene.loads:
            groups.setdefault(ld.time, []).append(ld)
        self.groups = []
        for func, loads in groups.items():
            F, P = model.load_case(tuple(loads))
            self.groups.append((func, F, P))
        # the loads on the free DOFs, where they are not zero (an edge, a point: a few
        # DOFs of the mesh); a load on a held DOF is taken by what holds it
        free = ~model.fixed
        self.at = np.flatnonzero(free & np.any([F != 0 for _, F, _ in self.groups] or
                                               [np.zeros(self.n, bool)], axis=0))
        self.forced = [(func, F[self.at]) for func, F, _ in self.groups if F[self.at].any()]
        self.driven = [(func, P) for func, _, P in self.groups if P.any()]
        self.none = np.zeros(self.n)
        self.none.flags.writeable = False
        self._last = None  # (buffer, factors) of the last force: a step load sums once

    @staticmethod
    def factor(func, t: float) -> float:
        if func is None:
            return 1.0 if t >= 0.0 else 0.0
        return func.value(t)

    def force(self, t: float, out: np.ndarray) -> np.ndarray:
        """``f_ext(t)`` on the DOFs :attr:`at` into ``out``, left as it is where no factor
        changed since the last call on it (a step load: once)."""
        g = [self.factor(func, t) for func, _ in self.forced]
        if self._last == (id(out), g):
            return out
        out[:] = 0.0
        for (_, F), gk in zip(self.forced, g):
            if gk:
                out += gk * F
        self._last = (id(out), g)
        return out

    def prescribed(self, t: float) -> np.ndarray:
        """The prescribed displacements at ``t`` (a read-only zero vector where none
        moves)."""
        if not self.driven:
            return self.none
        out = np.zeros(self.n)
        for func, P in self.driven:
            g = self.factor(func, t)
            if g:
                out += g * P
        return out


def initial_velocity(scene: Scene, model, masses: np.ndarray) -> np.ndarray:
    """(n_dofs,) the initial velocity: uniform ``[vx, vy]``, per material (``{name = [vx,
    vy]}``: each node takes the momentum-weighted mean of its triangles'), or a function of
    the node coordinates."""
    d = scene.dynamics
    gm = model.mesh
    v = np.zeros(model.n_dofs)
    if d.velocity is None:
        return v
    if callable(d.velocity):
        vx, vy = d.velocity(gm.points[:, 0].copy(), gm.points[:, 1].copy())
        v[0::2] = np.broadcast_to(np.asarray(vx, dtype=float), (gm.n_nodes,))
        v[1::2] = np.broadcast_to(np.asarray(vy, dtype=float), (gm.n_nodes,))
        if not np.isfinite(v).all():
            raise SceneError("dynamics.velocity", "<function>", "returned values that are "
                             "not finite")
        return v
    if isinstance(d.velocity, dict):
        # each triangle's momentum, a third to each vertex, over the vertex's mass
        names = model.scene.material_names
        vel = np.array([d.velocity.get(name, (0.0, 0.0)) for name in names])
        rho = triangle_densities(model)
        tri_mass = kernels.triangle_masses(gm.points, gm.triangles, rho,
                                           float(model.thickness))
        tv = vel[gm.tri_material]
        for c in (0, 1):
            p = np.bincount(gm.triangles.ravel(), weights=np.repeat(tri_mass * tv[:, c] / 3, 3),
                            minlength=gm.n_nodes)
            v[c::2] = p / masses[c::2]
        return v
    v[0::2], v[1::2] = d.velocity
    return v


def _check_dt(scene: Scene, stable: float, omega: float, types: int) -> StableStep:
    d = scene.dynamics
    if d.dt is None:
        return StableStep(omega, stable, SAFETY * stable, types)
    if d.dt > stable and not d.force:
        raise SceneError("dynamics.dt", d.dt, f"is above the stable step {stable:.6g} s "
                         f"(2 / omega_max, omega_max = {omega:.6g} rad/s from the elements); "
                         "take it out for 0.9 of it, or set force = true to run it anyway")
    return StableStep(omega, stable, d.dt, types, forced=d.dt > stable)


def simulate(scene: Scene, progress=None) -> DynamicResult:
    """Run a scene with ``[dynamics]`` by central differences; a
    :class:`~decm_fast.output.DynamicResult`.

    ``progress``: optional callable ``progress(step, steps)``, called every few steps.

    Raises
    ------
    SceneError
        For bad input, before any step (a ``dt`` above the stable step without ``force``,
        a probe in a hole).
    ConvergenceError
        When the run diverges (non-finite values, or a kinetic energy beyond every bound
        the energy put in allows) or its energy balance fails; it carries the history.
    """
    if not isinstance(scene, Scene):
        raise SceneError("scene", scene, "must be a Scene (from decm_fast.load_scene, or built "
                         "from decm_fast.Scene)")
    d = scene.dynamics
    if d is None:
        raise SceneError("dynamics", None, "simulate needs a scene with a [dynamics] section")
    t0 = time.perf_counter()
    mesh = build_mesh(scene)
    pairs = None
    if scene.relaxed_sides():
        mesh, pairs = split_twins(mesh, scene)
    model = Model(scene, mesh)
    probes = locate_probes(scene, mesh)
    masses = nodal_masses(model)
    damping = d.damping
    alpha = damping.mass if damping is not None else 0.0
    beta = damping.stiffness if damping is not None else 0.0
    omega, types = omega_bound(model)
    stable = _check_dt(scene, stable_step(omega, beta), omega, types)
    tau = stable.dt
    n_steps = max(1, int(math.ceil(d.duration / tau - 1e-9)))
    if n_steps > d.max_steps:
        raise SceneError("dynamics.duration", d.duration, f"needs {n_steps:,} steps of dt = "
                         f"{tau:.6g} s, more than max_steps = {d.max_steps:,}: shorten it, or "
                         "raise max_steps")
    every = d.output_every or max(1, -(-n_steps // FRAMES))
    n_frames = n_steps // every + 1
    if n_frames * 2 * model.n_dofs > MAX_FRAME_VALUES:
        raise SceneError("dynamics.output_every", every, f"keeps {n_frames:,} frames of "
                         f"{model.n_dofs:,} DOFs, more than {MAX_FRAME_VALUES:,} values; "
                         f"take at least {n_steps * 2 * model.n_dofs // MAX_FRAME_VALUES + 1}")
    log.info("explicit run: %d DOFs, %d steps of %.6g s (%.3f of the stable %.6g s; omega_max "
             "%.6g rad/s from %d distinct elements)", model.n_dofs, n_steps, tau, stable.ratio,
             stable.dt_crit, omega, types)
    forces = ElementForces(model)
    loads = LoadHistory(model)
    corrector = PairImpulses(pairs, masses, model.fixed, scene) if pairs is not None else None
    t1 = time.perf_counter()
    # one BLAS thread: OpenBLAS's threads left spinning after a NumPy call would take the
    # cores the kernels need
    with kernel_threads(1 if model.n_dofs < PARALLEL_DOFS else cpu_count()), \
            one_blas_thread():
        history, record, frames = _integrate(scene, model, masses, forces, loads, corrector,
                                             probes, tau, n_steps, every, alpha, beta,
                                             progress)
    t2 = time.perf_counter()
    run = DynamicRun(method="explicit", stable=stable, history=history, probes=record,
                     frames=frames, output_every=every,
                     pairs=corrector.record() if corrector is not None else None,
                     timings={"setup": t1 - t0, "steps": t2 - t1, "total": t2 - t0,
                              "per_step": (t2 - t1) / n_steps})
    return DynamicResult(scene=scene, model=model, run=run)


def _integrate(scene, model, masses, forces, loads, corrector, probes, tau, n_steps, every,
               alpha, beta, progress):
    n = model.n_dofs
    held = model.fixed
    held_at = np.flatnonzero(held).astype(np.int64)
    inv_m = np.where(held, 0.0, 1.0 / masses)
    gm = model.mesh
    # the probes' triangles: their operators and constitutive matrices, for the stresses
    ptri = np.array([p.triangle for p in probes], dtype=np.int64)
    tri = np.ascontiguousarray(gm.triangles[ptri]).reshape(len(ptri), 3)
    _, pB = kernels.triangle_operators(gm.points, tri)  # theirs only (M can be millions)
    index, Dtab = model.triangle_constitutive()
    pD = np.ascontiguousarray(Dtab[index[ptri]]).reshape(len(ptri), 3, 3)
    pdofs = np.ascontiguousarray((2 * tri[:, :, None] + np.arange(2)).reshape(len(ptri), 6))
    pnodes = np.array([p.nodes for p in probes], dtype=np.int64).reshape(len(probes), 3)
    pw = np.array([p.weights for p in probes], dtype=float).reshape(len(probes), 3)

    def probe_values(u, v, k):
        if probes:
            kernels.probe_sample(u, v, pnodes, pw, pdofs, pB, pD, rec_u, rec_v, rec_s, k)

    rec_t = tau * np.arange(n_steps + 1)
    rec_u = np.zeros((n_steps + 1, len(probes), 2))
    rec_v = np.zeros((n_steps + 1, len(probes), 2))
    rec_s = np.zeros((n_steps + 1, len(probes), 3))
    history = DynamicHistory.sized(n_steps, BALANCE_TOL)

    # the state before the first step: u(0), v(-1/2) = v0 - tau/2 a(0), so that v(1/2) is
    # the usual half step from v0; u(-1) = u(0) - tau v(-1/2)
    u = loads.prescribed(0.0).copy()
    v0 = initial_velocity(scene, model, masses)
    v0 = np.where(held, (u - loads.prescribed(-tau)) / tau, v0)
    f_at = loads.at
    f_ext = np.zeros(len(f_at))  # on the DOFs f_at
    f_int = forces(u)
    loads.force(0.0, f_ext)
    a0 = -inv_m * f_int  # the acceleration at t = 0
    a0[f_at] += inv_m[f_at] * f_ext
    v = np.where(held, v0, v0 - 0.5 * tau * a0)
    f_int_prev = forces(u - tau * v)
    H0 = 0.5 * float(masses @ (v * v)) + 0.5 * float(u @ f_int_prev)
    history.initial = H0
    budget = abs(H0) + 0.5 * float(masses @ (v0 * v0))
    works = np.zeros(4)  # external, supports, damping, contact
    v_new = np.empty(n)
    u_new = np.empty(n)
    v_held = np.zeros(n)
    f_contact = np.zeros(n)
    frames = []
    report = max(1, n_steps // 100)
    for k in range(n_steps):
        t = k * tau
        if k:
            f_int_prev, f_int = f_int, forces(u, f_int_prev)
            loads.force(t, f_ext)
        if loads.driven:  # the held DOFs' velocity to their next prescribed values
            v_held[held_at] = (loads.prescribed(t + tau)[held_at] - u[held_at]) / tau
        if corrector is None:  # nothing between the velocities and the update: one pass
            kin, strain, ext, react, damp, cont = kernels.leapfrog_advance(
                masses, inv_m, u, v, v_new, u_new, f_int, f_int_prev, f_at, f_ext, held_at,
                v_held, tau, alpha, beta)
        else:
            kernels.leapfrog_velocity(v, inv_m, f_int, f_int_prev, f_at, f_ext, held_at,
                                      v_held, v_new, tau, alpha, beta)
            corrector.correct(u, v_new, tau, t, f_contact)
            kin, strain, ext, react, damp, cont = kernels.advance(
                masses, u, v, v_new, u_new, f_int, f_int_prev, f_at, f_ext, f_contact,
                held_at, tau, alpha, beta)
        works += (ext, react, damp, cont)
        history.time[k] = t + tau
        history.kinetic[k] = kin
        history.strain[k] = strain
        history.external[k], history.supports[k], history.damping[k], \
            history.contact[k] = works
        history.balance[k] = kin + strain - H0 - (works[0] + works[1] + works[3] - works[2])
        history.steps = k + 1
        budget += abs(ext) + abs(react) + abs(cont)
        _check_step(history, k, t + tau, tau, kin, strain, H0, works, budget)
        # the instant t_k is whole now: its velocity is the mean of the dual ones around it
        frame = k % every == 0
        if probes or frame:
            v_k = 0.5 * (v + v_new) if k else v0
            probe_values(u, v_k, k)
            if frame:
                frames.append(Frame(k, t, u.copy(), v_k))
        u, u_new = u_new, u
        v, v_new = v_new, v
        if progress is not None and ((k + 1) % report == 0 or k + 1 == n_steps):
            progress(k + 1, n_steps)
    # the last instant: its velocity half a step on from the last dual one
    f_int_prev, f_int = f_int, forces(u, f_int_prev)
    loads.force(n_steps * tau, f_ext)
    v_last = np.empty(n)
    kernels.leapfrog_velocity(v, inv_m, f_int, f_int_prev, f_at, f_ext, held_at, v, v_last,
                              0.5 * tau, alpha, 0.5 * beta)
    probe_values(u, v_last, n_steps)
    frames.append(Frame(n_steps, n_steps * tau, u.copy(), v_last))
    record = ProbeRecord(tuple(probes), rec_t, rec_u, rec_v, rec_s)
    return history, record, frames


def _check_step(history, k, t, tau, kin, strain, H0, works, budget) -> None:
    """Raise where step ``k`` went wrong: values that are not finite, a kinetic energy past
    every bound the energy given allows (divergence), or an energy balance that fails."""
    if not (math.isfinite(kin) and math.isfinite(strain)):
        history.stopped = Failure.NON_FINITE
        raise ConvergenceError(f"the explicit run met values that are not finite at step "
                               f"{k + 1} (t = {t:.6g} s)", history, Failure.NON_FINITE)
    if kin > DIVERGENCE * budget and kin > 0.0:
        history.stopped = Failure.DIVERGED
        raise ConvergenceError(
            f"the explicit run diverged at step {k + 1} (t = {t:.6g} s): kinetic energy "
            f"{kin:.6g} J, {kin / budget:.3g} times every energy it was given ({budget:.6g} J);"
            f" dt = {tau:.6g} s", history, Failure.DIVERGED)
    scale = max(abs(H0), kin, abs(strain), float(np.abs(works).max()), 1e-300)
    if abs(history.balance[k]) > BALANCE_TOL * scale * max(1.0, math.sqrt(k + 1)):
        history.stopped = Failure.INACCURATE
        raise ConvergenceError(f"the energy balance of step {k + 1} fails: "
                               f"{history.balance[k]:.3e} J of {scale:.3e} J", history,
                               Failure.INACCURATE)
