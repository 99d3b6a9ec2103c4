"""Load steps at given factors: finer steps where the response changes fast."""

import numpy as np
import pytest

import decm_fast as d
from decm_fast.scene import SceneError


def bar(steps):
    return d.Scene(
        name="steps", grid=d.Grid(rows=1, cols=2, size=(0.1, 0.1)),
        mesh=d.MeshOptions(size=0.025), materials={"m": d.Material(E=1e9, nu=0.2)},
        elements=d.Elements(material="m"),
        supports=(d.Support(edge="left", fix=("x", "y")),),
        loads=(d.Load(kind="traction", edge="right", value=(1e5, 0.0)),),
        steps=steps, solver=d.SolverOptions(method="monolithic"))


def test_the_steps_run_at_the_given_factors():
    factors = (0.1, 0.15, 0.6, 1.0)
    res = d.solve(bar(d.Steps(factors=factors)))
    rows = res.step_table()
    assert [r["factor"] for r in rows] == pytest.approx(factors, rel=0, abs=0)
    umax = np.array([r["umax"] for r in rows])
    assert umax / umax[-1] == pytest.approx(factors, rel=1e-12)  # a linear bar
    assert d.Steps(factors=factors).count == 4
    assert d.Steps(count=4).load_factors == (0.25, 0.5, 0.75, 1.0)


def test_factors_that_do_not_end_at_the_full_load_are_refused():
    with pytest.raises(SceneError, match="end at 1"):
        d.Steps(factors=(0.5, 0.75))
