"""Explicit dynamics (Section 4, Eqs. 7-9): waves, free vibration, stability, impact, the
twin pairs, and bad input.

Oracles: the 1D wave speed ``c = sqrt(E / rho)`` and its reflection; the generalised
eigenproblem ``K x = omega^2 M x`` on the same mesh (scipy); conservation of momentum; the
merged-node run against the bonded-twin one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import decm_fast as d
from decm_fast.model.inertia import nodal_masses

E_STEEL, RHO_STEEL = 200e9, 7800.0
C_STEEL = (E_STEEL / RHO_STEEL) ** 0.5
SCENES = Path(__file__).parent.parent / "scenes"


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


# ---------------------------------------------------------------------- twin pairs
def two_blocks(duration, interface, velocity=None, loads=(), supports=(), rows=1, cols=2,
               size=0.005):
    mat = d.Material(E=E_STEEL, nu=0.3, rho=RHO_STEEL)
    return d.Scene(
        name="blocks", grid=d.Grid(rows=rows, cols=cols, size=(0.1, 0.05)),
        mesh=d.MeshOptions(size=size), materials={"a": mat, "b": mat},
        elements=d.Elements(material="a", override=(d.ElementOverride(material="b",
                                                                      cols=(cols - 1,)),)),
        supports=supports, loads=loads, interfaces=interface,
        dynamics=d.Dynamics(duration=duration, velocity=velocity),
        output=d.Output(figures=False, vtu=False))


def momentum(result, frame):
    m = nodal_masses(result.model)
    return np.array([m[0::2] @ frame.v[0::2], m[1::2] @ frame.v[1::2]])


def test_impact_through_a_contact_interface_keeps_momentum_and_never_overlaps():
    L = 0.1
    r = d.simulate(two_blocks(3 * L / C_STEEL, (d.Interface(kind="contact", between="cols"),),
                              velocity={"a": [1.0, 0.0]}))
    p0 = momentum(r, r.frames[0])
    assert p0[0] > 0
    for f in r.frames:
        np.testing.assert_allclose(momentum(r, f), p0, rtol=0, atol=1e-10 * p0[0])
    pairs = r.run.pairs
    assert pairs.worst_overlap <= 1e-12 * 1.0 * r.dt  # of what one step moves at 1 m/s
    # equal blocks: the struck one leaves with (nearly) all the momentum, as 1D bars do
    m = nodal_masses(r.model)
    right = r.points[:, 0] > L + 1e-9
    last = r.frames[-1]
    assert m[0::2][right] @ last.v[0::2][right] > 0.9 * p0[0]
    assert r.history.contact[r.history.steps - 1] < 0  # the plastic impacts dissipate
    assert r.history.final_gap < 1e-10


def test_bonded_twin_pairs_equal_the_merged_nodes():
    """A cohesive interface that never breaks ties its twin copies by impulses; the run
    equals the one with the twin nodes merged, to round-off."""
    clamp = (d.Support(edge="left"),)
    load = (d.Load(kind="traction", edge="right", value=(0.0, -2e6),
                   time=d.TimeFunction(kind="ramp", rise=2e-5)),)
    duration = 6e-5
    merged = d.simulate(two_blocks(duration, (), loads=load, supports=clamp, rows=2,
                                   size=0.01))
    tied = d.simulate(two_blocks(duration, (d.Interface(
        kind="cohesive", between="all", tensile_strength=1e12, shear_strength=1e12),),
        loads=load, supports=clamp, rows=2, size=0.01))
    assert len(tied.run.pairs.tied) > 10 and tied.run.pairs.tied.all()
    assert merged.dt == pytest.approx(tied.dt, rel=1e-12)
    gm = tied.model.mesh
    for fm, ft in zip(merged.frames, tied.frames):
        um = fm.u.reshape(-1, 2)[gm.copy_of]
        scale = np.abs(fm.u).max()
        np.testing.assert_allclose(ft.u.reshape(-1, 2), um, rtol=0, atol=1e-11 * scale)
    assert np.abs(merged.u).max() > 0


def test_a_cohesive_interface_debonds_when_the_tension_wave_arrives():
    """A step tension at the right end: the wave crosses the right block in L / c and
    loads the interface to sigma, twice its tensile strength: every pair debonds then."""
    L, sigma = 0.1, 2e6
    scene = two_blocks(1.5 * L / C_STEEL, (d.Interface(
        kind="cohesive", between="cols", tensile_strength=0.5 * sigma, shear_strength=1e12),),
        loads=(d.Load(kind="traction", edge="right", value=(sigma, 0.0),
                      time=d.TimeFunction(kind="step")),),
        supports=(d.Support(edge="left", fix=("x",)), d.Support(point=(0.0, 0.0))))
    r = d.simulate(scene)
    pairs = r.run.pairs
    assert not pairs.tied.any()
    first = np.nanmin(pairs.debonded_at)
    assert first == pytest.approx(L / C_STEEL, rel=0.05)
    assert np.nanmax(pairs.debonded_at) < 1.2 * L / C_STEEL


# ---------------------------------------------------------------------- dynamic relaxation
def test_dynamic_relaxation_reaches_the_static_answer():
    scene = d.load_scene(SCENES / "paper_3x3.toml")
    fast = d.solve(scene, method="decm-fast", tol=1e-10)
    dr = d.solve(scene, method="dynamic-relaxation", tol=1e-8, max_cycles=100_000)
    assert dr.method == "dynamic-relaxation"
    assert dr.history.final_gap <= 1e-8
    assert dr.history.iterations > 100  # it relaxes: steps, not one solve
    err = np.abs(dr.u - fast.u).max() / np.abs(fast.u).max()
    assert err < 1e-6  # measured 1.3e-7 at tol 1e-8 (the residual times the conditioning)
    with pytest.raises(d.ConvergenceError) as e:
        d.solve(scene, method="dynamic-relaxation", tol=1e-8, max_cycles=50)
    assert e.value.reason == "max_cycles" and e.value.history.gaps


def test_dynamic_relaxation_refuses_contact_before_any_work():
    scene = d.load_scene(SCENES / "contact_friction_blocks.toml")
    with pytest.raises(d.SceneError, match="solver.method"):
        d.solve(scene, method="dynamic-relaxation")


# ---------------------------------------------------------------------- files and the CLI
def test_cli_run_writes_the_dynamic_outputs(tmp_path, capsys):
    from decm_fast.cli import main

    out = tmp_path / "impact"
    assert main(["run", str(SCENES / "dynamics_impact.toml"), "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "energy.csv", "probes.csv", "energy.png", "probes.png",
            "steps.pvd", "result.vtu"} <= names
    frames = sorted(n for n in names if n.startswith("frame_"))
    pvd = (out / "steps.pvd").read_text()
    assert len(frames) == pvd.count("<DataSet") and len(frames) <= 101
    assert 'timestep="0"' in pvd
    head = (out / "probes.csv").read_text().splitlines()[0].split(",")
    assert head[:8] == ["time", "contact_ux", "contact_uy", "contact_vx", "contact_vy",
                        "contact_sxx", "contact_syy", "contact_sxy"]
    import json

    s = json.loads((out / "summary.json").read_text())
    assert s["dt"] <= s["dt_crit"] and s["dt_ratio"] == pytest.approx(0.9)
    assert s["history"]["balance_relative"] < 1e-10
    assert "dt_crit" in capsys.readouterr().out


@pytest.mark.parametrize("edit, key", [
    (lambda t: t.replace(", rho = 7800 }", " }", 1), "rho"),
    (lambda t: t.replace("duration = 8.0e-5", "duration = -8.0e-5"), "duration"),
    (lambda t: t.replace("duration = 8.0e-5", "duration = 8.0e-5\ndt = -1e-7"), "dt"),
    (lambda t: t.replace("at = [0.2, 0.025]", "at = [0.3, 0.025]"), "probes[1].at"),
    (lambda t: t.replace("velocity = { striker", "velocity = { stryker"), "velocity"),
    (lambda t: t + '\n[[loads]]\nkind = "traction"\nedge = "right"\nvalue = [1e6, 0]\n'
     'time = { kind = "pulse" }\n', "kind"),
])
def test_bad_dynamic_scene_leaves_out_untouched(tmp_path, capsys, edit, key):
    from decm_fast.cli import main

    scene = tmp_path / "bad.toml"
    scene.write_text(edit((SCENES / "dynamics_impact.toml").read_text()))
    out = tmp_path / "out"
    assert main(["run", str(scene), "--out", str(out)]) == 2
    assert not out.exists()
    assert key in capsys.readouterr().err


def test_identical_for_one_and_two_threads(tmp_path):
    """The explicit kernels (element forces, gather, update, energies) give the same bits
    for 1 and 2 Numba threads, each in a fresh process (small models made to take the
    parallel path)."""
    from conftest import in_numba_threads

    code = """
    import decm_fast as d
    import decm_fast.analysis.dynamics as dyn
    dyn.PARALLEL_DOFS = 0
    from test_dynamics import SCENES, cantilever
    for name, scene in (("cantilever", cantilever(duration=2e-3)),
                        ("impact", d.load_scene(SCENES / "dynamics_impact.toml"))):
        r = d.simulate(scene)
        out[name + "_u"] = r.u
        out[name + "_energy"] = r.history.energy
        out[name + "_probes"] = r.probes.displacement
    """
    one = in_numba_threads(code, 1, tmp_path)
    two = in_numba_threads(code, 2, tmp_path)
    for k in one:
        assert np.array_equal(one[k], two[k]), k


# ---------------------------------------------------------------------- loads, damping
def test_time_functions():
    assert d.TimeFunction(kind="step", start=1.0).value(0.5) == 0.0
    assert d.TimeFunction(kind="step", start=1.0).value(1.0) == 1.0
    ramp = d.TimeFunction(kind="ramp", start=1.0, rise=2.0)
    assert [ramp.value(t) for t in (0.0, 2.0, 3.0, 9.0)] == [0.0, 0.5, 1.0, 1.0]
    sine = d.TimeFunction(kind="sine", frequency=50.0, phase=0.5)
    assert sine.value(0.003) == pytest.approx(np.sin(2 * np.pi * 50 * 0.003 + 0.5), rel=1e-15)
    table = d.TimeFunction(kind="table", times=[0.0, 1.0, 3.0], values=[0.0, 2.0, 1.0])
    np.testing.assert_allclose(table(np.array([0.5, 2.0, 5.0])), [1.0, 1.5, 1.0])
    assert table.value(2.0) == 1.5
    for kw, key in (({"kind": "ramp"}, "rise"), ({"kind": "sine"}, "frequency"),
                    ({"kind": "table", "times": [0.0, 1.0], "values": [1.0]}, "values"),
                    ({"kind": "table", "times": [1.0, 0.0], "values": [0.0, 1.0]}, "times"),
                    ({"kind": "step", "rise": 1.0}, "rise")):
        with pytest.raises(d.SceneError, match=key):
            d.TimeFunction(**kw)


def test_mass_damping_decays_the_first_mode_at_its_rate():
    """Free vibration in the first mode's shape with mass damping alpha: the tip's
    amplitude decays as exp(-alpha t / 2)."""
    alpha = 40.0

    def first_mode(x, y):
        return 0.0 * x, -0.1 * x ** 2

    scene = cantilever(duration=0.05, load=False, velocity=first_mode,
                       damping=d.Damping(mass=alpha))
    r = d.simulate(scene)
    t, y = r.probes.time, r.probes.displacement[:, 0, 1]
    # the amplitude at successive minima of the tip (it swings down first)
    lows = np.flatnonzero((y[1:-1] < y[:-2]) & (y[1:-1] <= y[2:])) + 1
    lows = lows[y[lows] < 0.5 * y.min()]
    assert len(lows) >= 3
    rate = -np.polyfit(t[lows], np.log(-y[lows]), 1)[0]
    assert rate == pytest.approx(alpha / 2, rel=0.03)
    h = r.history
    assert h.damping[h.steps - 1] > 0.5 * h.initial  # most of the energy dissipated
    assert h.final_gap < 1e-10


def test_displacement_control_follows_its_time_function():
    """The right end of a strip driven by a ramp: its copies follow the ramp exactly, and
    the work done on them is booked as the supports'."""
    mat = d.Material(E=E_STEEL, nu=0.0, rho=RHO_STEEL)
    rise = 4e-4
    scene = d.Scene(
        name="driven", grid=d.Grid(rows=1, cols=4, size=(0.25, 0.05)),
        mesh=d.MeshOptions(size=0.0125), materials={"matrix": mat},
        supports=(d.Support(edge="left", fix=("x",)), d.Support(point=(0.0, 0.0))),
        loads=(d.Load(kind="displacement", edge="right", value={"x": 1e-4},
                      time=d.TimeFunction(kind="ramp", rise=rise)),),
        dynamics=d.Dynamics(duration=6e-4),
        probes=(d.Probe(at=(1.0, 0.025), name="end"),),
        output=d.Output(figures=False, vtu=False))
    r = d.simulate(scene)
    t = r.probes.time
    np.testing.assert_allclose(r.probes.displacement[:, 0, 0], 1e-4 * np.clip(t / rise, 0, 1),
                               rtol=1e-12, atol=1e-18)
    h = r.history
    assert h.supports[h.steps - 1] > 0
    assert h.final_gap < 1e-10


def test_element_forces_equal_the_assembled_product():
    """Both layouts of the element-by-element product (a stiffness shared by a block of
    elements, whole; an element's own, its upper triangle) give the assembled K u, and the
    absolute row sums bound the assembled matrix's (Gershgorin)."""
    from decm_fast.mesh import build_mesh
    from decm_fast.model import Model
    from decm_fast.model.forces import ElementForces
    from decm_fast.scene import workloads

    for scene in (workloads.periodic(3), workloads.random(3)):
        model = Model(scene, build_mesh(scene))
        forces = ElementForces(model)
        assert forces.shared
        K = model.global_stiffness().tocsr()
        u = np.random.default_rng(1).standard_normal(model.n_dofs)
        ref = K @ u
        np.testing.assert_allclose(forces(u), ref, rtol=0, atol=1e-12 * np.abs(ref).max())
        rows = np.asarray(abs(K).sum(axis=1)).ravel()
        assert (forces.absolute_row_sums() >= rows * (1 - 1e-12)).all()


def test_a_block_sliding_on_a_frictional_bed_decelerates_at_mu_g():
    """A block launched at 1 m/s along a contact interface with mu = 0.5 under its weight:
    the tangential impulses, capped at mu times the normal ones, slow it at mu g (the
    block stiff enough to slide as one: a soft one sticks and slips along its base)."""
    mu, g, rho = 0.5, 9.81, 1000.0
    mat = d.Material(E=1e8, nu=0.3, rho=rho)
    scene = d.Scene(
        name="slide", grid=d.Grid(rows=2, cols=1, size=(0.2, 0.05)),
        mesh=d.MeshOptions(size=0.0125), materials={"block": mat, "base": mat},
        elements=d.Elements(material="block", override=(d.ElementOverride(material="base",
                                                                          rows=(1,)),)),
        supports=(d.Support(edge="bottom"),),
        loads=(d.Load(kind="body", value=(0.0, -rho * g)),),
        interfaces=(d.Interface(kind="contact", between="rows", friction=mu),),
        dynamics=d.Dynamics(duration=0.15, velocity={"block": [1.0, 0.0]},
                            output_every=50),
        output=d.Output(figures=False, vtu=False))
    r = d.simulate(scene)
    m = nodal_masses(r.model)[0::2]
    top = r.points[:, 1] > 0.05 + 1e-9
    t = np.array([f.time for f in r.frames])
    v = np.array([m[top] @ f.v[0::2][top] for f in r.frames]) / m[top].sum()
    late = t > 0.01
    assert -np.polyfit(t[late], v[late], 1)[0] == pytest.approx(mu * g, rel=0.03)
    assert r.run.pairs.worst_overlap < 1e-15
    assert r.history.contact[r.history.steps - 1] < 0  # friction dissipates
    assert r.history.final_gap < 1e-8
