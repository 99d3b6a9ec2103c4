"""Every returned field is verified (decm_fast.analysis.equilibrium): the residual of
K u = f + reactions, element by element, with the pair copies' forces summed, relative to the
step's force scale; a field above its bound, or one moving by more than the domain, ends the
run with ConvergenceError and its history, and nothing is written."""

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from conftest import grid_scene

import decm_fast as d
from decm_fast.analysis.equilibrium import bound, equilibrium, verified
from decm_fast.errors import SingularMatrixError
from decm_fast.solvers import SOLVERS

MAT = {"m": d.Material(E=2e7, nu=0.3)}


def lever(gap):
    """A 1 x 2 strip held at (0, 0) and, vertically only, at (gap, 0): a lever arm of
    ``gap`` against the rotation that the sideways traction on top drives."""
    return d.Scene(grid=d.Grid(1, 2, size=(0.05, 0.05)), mesh=d.MeshOptions(size=0.01),
                   materials=MAT, elements=d.Elements(material="m"),
                   supports=(d.Support(point=(0.0, 0.0), fix=("x", "y")),
                             d.Support(point=(gap, 0.0), fix=("y",))),
                   loads=(d.Load(kind="traction", edge="top", value=(1e4, 0.0)),))


@pytest.mark.parametrize("method", ["monolithic", "decm-fast", "decm-direct", "decm"])
def test_every_step_of_every_method_carries_its_equilibrium(method):
    res = d.solve(grid_scene(2, 2, mesh=0.01, radius=0.012, inclusion_size=0.004),
                  method=method, check=False)
    eq = res.steps[-1].equilibrium
    factor = SOLVERS[method].residual_factor
    assert eq.bound == bound(res.run.history.tol, factor)
    assert 0 <= eq.residual <= eq.bound and eq.scale > 0
    summary = res.summary()["equilibrium"]
    assert summary["residual"] == eq.residual and summary["bound"] == eq.bound
    # the direct solves leave round-off, the iterative ones their tolerance
    if method in ("monolithic", "decm-direct"):
        assert eq.residual < 1e-9


def test_contact_and_crack_steps_sum_the_pair_forces():
    """Copies of a node that pairs join carry equal and opposite forces: summed, they balance
    (a contact scene and a cracking run, every step)."""
    contact = d.solve(d.load_scene(d.shipped_scene("contact_friction_blocks")), check=False)
    assert all(st.equilibrium.residual < 1e-10 for st in contact.steps)
    crack = d.solve(d.load_scene(d.shipped_scene("crack_notched_beam")), method="monolithic")
    assert all(st.equilibrium.residual < 1e-10 for st in crack.steps)
    rows = crack.step_table()
    assert all(r["residual"] == st.equilibrium.residual for r, st in zip(rows, crack.steps))


def test_a_spoiled_field_is_named_inaccurate():
    res = d.solve(grid_scene(2, 2, mesh=0.01), method="monolithic", check=False)
    st, model = res.steps[-1], res.model
    free = np.flatnonzero(~model.fixed)
    u = st.u.copy()
    u[free[len(free) // 2]] *= 1.01  # one displacement off by 1%
    bad = replace(st, u=u)
    eq = equilibrium(model, bad.loads, bad.u, model.prescribed(bad.factor), bad.tables, 1e-8)
    assert eq.residual > eq.bound
    with pytest.raises(d.ConvergenceError) as err:
        verified(bad, model, res.scene.solver, res.run.history)
    assert err.value.reason == "inaccurate" and err.value.history is res.run.history
    assert "not in equilibrium" in str(err.value)


@pytest.mark.parametrize("method", ["monolithic", "decm-fast", "decm-direct"])
def test_a_nearly_free_rigid_mode_is_refused(method):
    """A lever arm of 1e-6 m: the solve balances (monolithic to 3e-8) but the strip turns by
    130 m; 1e-13 m: the factorizations' rank test refuses it before."""
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(lever(1e-6), method=method, check=False)
    assert err.value.reason == "unrestrained" and "rigid-body mode" in str(err.value)
    with pytest.raises(SingularMatrixError, match="singular"):
        d.solve(lever(1e-13), method=method, check=False)
    ok = d.solve(lever(0.1), method=method, check=False)  # held at both ends
    assert ok.steps[-1].equilibrium.residual <= ok.steps[-1].equilibrium.bound


LEVER_TOML = """
[grid]
rows = 1
cols = 2
size = [0.05, 0.05]

[mesh]
size = 0.01

[materials.m]
E = 2e7
nu = 0.3

[elements]
material = "m"

[[supports]]
point = [0.0, 0.0]
fix = ["x", "y"]

[[supports]]
point = [1e-6, 0.0]
fix = ["y"]

[[loads]]
kind = "traction"
edge = "top"
value = [1e4, 0.0]
"""


def test_the_cli_writes_nothing_for_an_unrestrained_field(tmp_path):
    scene = tmp_path / "lever.toml"
    scene.write_text(LEVER_TOML)
    assert d.load_scene(scene).supports == lever(1e-6).supports
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "decm_fast.cli", "run", str(scene), "--out",
                        str(out)], capture_output=True, text=True)
    assert p.returncode == 3
    assert "rigid-body mode" in p.stderr and "nothing was written" in p.stderr
    assert "Traceback" not in p.stderr and not out.exists()


def test_matrix_free_reactions_equal_the_stored_products(monkeypatch):
    from decm_fast.model import model as model_module
    from decm_fast.scene import workloads

    scene = workloads.random(3, seed=2)
    res = d.solve(scene, method="monolithic")
    model = res.model
    rng = np.random.default_rng(1)
    U = rng.standard_normal((model.n_dofs, 3))
    loads = model.loads(1.0)
    dofs = np.flatnonzero(model.fixed)
    monkeypatch.setattr(model_module, "SHARED_PRODUCTS", 1)  # through the stiffnesses
    stored = model.reactions(U, loads), model.reactions(U[:, 0], None, dofs=dofs)
    monkeypatch.setattr(model_module, "SHARED_PRODUCTS", 10**9)  # triangle by triangle
    free = model.reactions(U, loads), model.reactions(U[:, 0], None, dofs=dofs)
    for a, b in zip(stored, free):
        assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()
