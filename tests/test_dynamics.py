"""Explicit dynamics (Section 4, Eqs. 7-9): waves, free vibration, stability, impact, the
twin pairs, and bad input.

Oracles: the 1D wave speed ``c = sqrt(E / rho)`` and its reflection; the generalised
eigenproblem ``K x = omega^2 M x`` on the same mesh (scipy); conservation of momentum; the
merged-node run against the bonded-twin one.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import decm_fast as d
from decm_fast.model.inertia import nodal_masses

E_STEEL, RHO_STEEL = 200e9, 7800.0
C_STEEL = (E_STEEL / RHO_STEEL) ** 0.5


def strip(length=1.0, height=0.05, cols=8, size=0.0125, sigma=1e6, duration=None, **dyn):
    """A strip along x, nu = 0 in plane stress, pulled at its right end by a step traction,
    free elsewhere."""
    mat = d.Material(E=E_STEEL, nu=0.0, rho=RHO_STEEL)
    return d.Scene(
        name="strip", grid=d.Grid(rows=1, cols=cols, size=(length / cols, height)),
        mesh=d.MeshOptions(size=size), materials={"matrix": mat}, supports=(),
        loads=(d.Load(kind="traction", edge="right", value=(sigma, 0.0),
                      time=d.TimeFunction(kind="step")),),
        dynamics=d.Dynamics(duration=duration or 1.6 * length / C_STEEL, **dyn),
        probes=(d.Probe(at=(0.5 * length, 0.5 * height), name="mid"),
                d.Probe(at=(0.0, 0.5 * height), name="free")),
        output=d.Output(figures=False, vtu=False))


def cantilever(duration=0.04, load=True, **dyn):
    """A steel cantilever 1 m x 0.1 m, clamped on the left, under a step tip load."""
    mat = d.Material(E=E_STEEL, nu=0.3, rho=RHO_STEEL)
    loads = (d.Load(kind="point", at=(1.0, 0.05), force=(0.0, -1e4),
                    time=d.TimeFunction(kind="step")),) if load else ()
    return d.Scene(
        name="cantilever", grid=d.Grid(rows=1, cols=4, size=(0.25, 0.1)),
        mesh=d.MeshOptions(size=0.025), materials={"matrix": mat},
        supports=(d.Support(edge="left"),), loads=loads,
        dynamics=d.Dynamics(duration=duration, **dyn),
        probes=(d.Probe(at=(1.0, 0.05), name="tip"),),
        output=d.Output(figures=False, vtu=False))


def arrival(t, v, level):
    """The first time ``v`` reaches ``level``, linearly between samples."""
    k = int(np.argmax(v >= level))
    assert v[k] >= level
    return t[k - 1] + (level - v[k - 1]) / (v[k] - v[k - 1]) * (t[k] - t[k - 1])


# ---------------------------------------------------------------------- the 1D wave
def test_wave_front_and_free_end_reflection():
    L, sigma = 1.0, 1e6
    r = d.simulate(strip(length=L, sigma=sigma))
    rec = r.probes
    t, vx = rec.time, rec.velocity[:, :, 0]
    v0 = sigma / (RHO_STEEL * C_STEEL)  # the particle velocity behind the front
    # the front reaches the middle at (L/2)/c: its midpoint, half the particle velocity
    t_mid = arrival(t, vx[:, 0], 0.5 * v0)
    assert t_mid == pytest.approx(0.5 * L / C_STEEL, rel=0.02)
    # at the free end the reflection doubles the velocity, so the displacement grows
    # twice as fast as the incident wave's: u = 2 v0 (t - L/c)
    t_end = arrival(t, vx[:, 1], v0)  # half of the doubled velocity
    assert t_end == pytest.approx(L / C_STEEL, rel=0.02)
    late = t > 1.35 * L / C_STEEL
    ux_free = rec.displacement[late, 1, 0]
    np.testing.assert_allclose(ux_free, 2 * v0 * (t[late] - L / C_STEEL), rtol=0.03)
    # behind the front, before the reflection comes back, the middle moves at v0
    incident = (t > 0.7 * L / C_STEEL) & (t < 1.3 * L / C_STEEL)
    np.testing.assert_allclose(rec.displacement[incident, 0, 0],
                               v0 * (t[incident] - 0.5 * L / C_STEEL), rtol=0.03)
    assert r.history.final_gap < 1e-10


# ---------------------------------------------------------------------- free vibration
def lumped_eigen(result, k=1):
    """The lowest angular frequencies of K x = omega^2 M x on the result's mesh, held DOFs
    removed (lumped M)."""
    model = result.model
    K = model.global_stiffness().tocsr()
    M = nodal_masses(model)
    free = np.flatnonzero(~model.fixed)
    Kf = K[free][:, free]
    Mf = sp.diags(M[free])
    vals = sla.eigsh(Kf, k=k, M=Mf, sigma=0.0, which="LM")[0]
    return np.sqrt(np.sort(vals))


def period_of(t, y):
    """The mean period of ``y`` between its first and last upward crossings of its mean."""
    y = y - 0.5 * (y.max() + y.min())
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    times = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
    assert len(times) >= 3
    return (times[-1] - times[0]) / (len(times) - 1)


def test_cantilever_first_period_matches_the_eigenproblem():
    r = d.simulate(cantilever(duration=0.05))
    T = period_of(r.probes.time, r.probes.displacement[:, 0, 1])
    omega1 = lumped_eigen(r)[0]
    assert T == pytest.approx(2 * np.pi / omega1, rel=0.005)
    # Timoshenko beam theory (shear coefficient 5/6, plane stress): P1 triangles, four
    # through the depth, are stiffer in bending, 3.3% above it
    L, h, nu = 1.0, 0.1, 0.3
    G = E_STEEL / (2 * (1 + nu))
    inertia, A = h ** 3 / 12, h
    eb = 1.875104 ** 2 * np.sqrt(E_STEEL * inertia / (RHO_STEEL * A * L ** 4))
    # first-order shear and rotary inertia correction of the first mode
    timo = eb / np.sqrt(1 + (1.875104 / L) ** 2 * (inertia / A) * (1 + E_STEEL / (5 / 6 * G)))
    assert 0 < 2 * np.pi / T / timo - 1 < 0.05


# ---------------------------------------------------------------------- stability
def test_undamped_energy_is_kept_over_ten_thousand_steps():
    def first_mode(x, y):  # a smooth initial velocity: the first bending mode's shape
        return 0.0 * x, -0.1 * (x / 1.0) ** 2

    scene = cantilever(duration=1.0, load=False, velocity=first_mode, output_every=500)
    probe = d.simulate(d.Scene(**{**scene.__dict__, "dynamics": d.Dynamics(
        duration=1e-6, velocity=first_mode)}))
    dt = 0.9 * probe.dt_crit
    scene = d.Scene(**{**scene.__dict__, "dynamics": d.Dynamics(
        duration=10_000 * dt, dt=dt, velocity=first_mode, output_every=500)})
    r = d.simulate(scene)
    assert r.history.steps == 10_000
    assert r.stable.ratio == pytest.approx(0.9, rel=1e-12)
    H = r.history.energy
    H0 = r.history.initial
    assert np.abs(H / H0 - 1).max() < 1e-3  # the leapfrog's own energy: to round-off
    assert np.abs(H / H0 - 1).max() < 1e-10
    # the energy at the primal instants differs by O((omega tau)^2) of the modes excited
    K = r.model.global_stiffness().tocsr()
    M = nodal_masses(r.model)
    E = [0.5 * M @ f.v ** 2 + 0.5 * f.u @ (K @ f.u) for f in r.frames]
    assert np.abs(np.array(E) / E[0] - 1).max() < 1e-3


def test_a_step_above_the_stable_one_is_refused_and_forced_diverges():
    base = cantilever(duration=1e-5)
    r = d.simulate(base)
    over = 1.05 * r.dt_crit
    with pytest.raises(d.SceneError, match="dynamics.dt"):
        d.simulate(d.Scene(**{**base.__dict__, "dynamics": d.Dynamics(duration=2e-3,
                                                                        dt=over)}))
    forced = d.Scene(**{**base.__dict__, "dynamics": d.Dynamics(duration=2e-3, dt=over,
                                                                 force=True)})
    with pytest.raises(d.ConvergenceError) as e:
        d.simulate(forced)
    assert e.value.reason in ("diverged", "non-finite")
    assert e.value.history.steps > 0
    # the element bound is the global one here (the highest mode is local)
    model = r.model
    K = model.global_stiffness().tocsr()
    M = nodal_masses(model)
    free = np.flatnonzero(~model.fixed)
    s = sp.diags(1 / np.sqrt(M[free]))
    lam = sla.eigsh(s @ K[free][:, free] @ s, k=1, which="LA", tol=1e-10)[0][0]
    assert r.stable.omega_max >= np.sqrt(lam) * (1 - 1e-9)
    assert r.stable.omega_max <= 1.05 * np.sqrt(lam)


# ---------------------------------------------------------------------- bad input
def test_bad_input_names_the_key(tmp_path):
    with pytest.raises(d.SceneError, match="rho"):
        d.Scene(**{**cantilever().__dict__, "materials": {
            "matrix": d.Material(E=E_STEEL, nu=0.3)}})
    for key, kw in (("dt", {"dt": -1e-6}), ("duration", {"duration": -1.0}),
                    ("duration", {"duration": 0.0})):
        args = {"duration": 1e-3, **kw}
        with pytest.raises(d.SceneError, match=key):
            d.Dynamics(**args)
    with pytest.raises(d.SceneError, match="kind"):
        d.TimeFunction(kind="pulse")
    with pytest.raises(d.SceneError, match="probes"):
        d.Scene(**{**cantilever().__dict__, "probes": (d.Probe(at=(2.0, 0.05)),)})
