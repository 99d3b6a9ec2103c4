"""The Python API refuses misuse with a SceneError that names the right key, never with a
bare TypeError, AttributeError or ValueError from inside (the cases a new user met)."""

import numpy as np
import pytest

import decm_fast as d

MAT = {"m": d.Material(E=2e7, nu=0.3), "s": d.Material(E=2e10, nu=0.3)}


def scene(**kw):
    args = dict(grid=d.Grid(1, 1, size=(0.05, 0.05)), mesh=d.MeshOptions(size=0.01),
                materials=MAT, elements=d.Elements(material="m"),
                supports=(d.Support(edge="bottom"),),
                loads=(d.Load(kind="traction", edge="top", value=(0.0, 1e4)),))
    args.update(kw)
    return d.Scene(**args)


CASES = {
    "a NaN in a NumPy size": (lambda: d.Grid(1, 1, size=np.array([np.nan, 0.05])),
                              "size = [nan, 0.05]"),
    "supports = None": (lambda: scene(supports=None), "supports = None"),
    "one Support, not a list": (lambda: scene(supports=d.Support(edge="bottom")),
                                "supports = {"),
    "one Load, not a list": (lambda: scene(loads=d.Load(kind="traction", edge="top",
                                                        value=(0.0, 1.0))), "loads = {"),
    "materials as a list": (lambda: scene(materials=[d.Material(E=1.0, nu=0.3)]),
                            "materials = ["),
    "load_scene(None)": (lambda: d.load_scene(None), "<file> = None"),
    "solve({})": (lambda: d.solve({}), "scene = {}"),
    "a body force of the wrong shape": (
        lambda: d.solve(scene(loads=(d.Load(kind="body", value=lambda x, y: np.zeros(3)),))),
        "loads[0].value = <function>"),
    # the right key named
    "grid.size at 1e308": (lambda: scene(grid=d.Grid(1, 1, size=(1e308, 0.05))),
                           "size = [1e+308, 0.05]"),
    "a radius far beyond its element": (
        lambda: scene(inclusions=(d.Inclusion(shape="circle", center=(0.025, 0.025),
                                              radius=12500.0, material="s"),)),
        "inclusions[0].radius = 12500.0"),
    "too many columns": (lambda: d.Grid(10, 200_000, size=(1.0, 1.0)), "cols = 200000"),
    # the checks of a polygon are quadratic in its vertices: 20,000 took 6 GB before
    "a polygon of 20,000 vertices": (
        lambda: d.Inclusion(shape="polygon", material="s", vertices=[
            (0.025 + 0.01 * np.cos(t), 0.025 + 0.01 * np.sin(t))
            for t in np.linspace(0, 2 * np.pi, 20_000, endpoint=False)]),
        "vertices = '<20,000 points>'"),
    # a vertex on one of its own edges: the polygon touches itself, and Triangle crashed
    "a polygon with a vertex on its own edge": (
        lambda: d.Inclusion(shape="polygon", material="s", vertices=[
            (0.01, 0.01), (0.04, 0.01), (0.04, 0.04), (0.025, 0.01), (0.01, 0.04)]),
        "vertex [0.025, 0.01] (position 3) lies on the edge from [0.01, 0.01] to [0.04, 0.01]"),
    # what no analysis solves, refused when the scene is built or its solver changed
    "dynamic relaxation with contact, through with_solver": (
        lambda: scene(grid=d.Grid(1, 2, size=(0.05, 0.05)),
                      interfaces=(d.Interface(kind="contact", between="cols"),))
        .with_solver(method="dynamic-relaxation"),
        "solver.method = 'dynamic-relaxation': solves bonded linear scenes, not contact"),
    "dynamic relaxation of an effective law, through solve": (
        lambda: d.solve(scene(materials={"m": d.Material(E=1e9, nu=0.2, law=d.Law(
            kind="effective", strain=(0.0, 1e-3, 2e-3), stress=(0.0, 1e6, 1.5e6)))}),
            method="dynamic-relaxation"),
        "solver.method = 'dynamic-relaxation': solves bonded linear scenes, not effective"),
    "dynamic relaxation of cracks, in the scene": (
        lambda: scene(cracks=(d.Crack(start=(0.0, 0.025), end=(0.01, 0.025)),),
                      solver=d.SolverOptions(method="dynamic-relaxation")),
        "solver.method = 'dynamic-relaxation': solves bonded linear scenes, not cracks"),
    "cracks with a cohesive interface, by the paper's sweeps": (
        lambda: scene(grid=d.Grid(1, 2, size=(0.05, 0.05)),
                      interfaces=(d.Interface(kind="cohesive", between="cols",
                                              tensile_strength=1e5),),
                      cracks=(d.Crack(start=(0.0, 0.025), end=(0.01, 0.025)),)),
        "solver.method = 'decm': cracks together with contact or cohesive interfaces"),
    "cracks with a cohesive interface, the sweeps chosen through with_solver": (
        lambda: scene(grid=d.Grid(1, 2, size=(0.05, 0.05)),
                      interfaces=(d.Interface(kind="cohesive", between="cols",
                                              tensile_strength=1e5),),
                      cracks=(d.Crack(start=(0.0, 0.025), end=(0.01, 0.025)),),
                      solver=d.SolverOptions(method="monolithic")).with_solver(method="decm"),
        "solver.method = 'decm': cracks together with contact or cohesive interfaces"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_misuse_is_a_scene_error_naming_the_key(case):
    make, named = CASES[case]
    with pytest.raises(d.SceneError) as err:
        make()
    assert named in str(err.value)
