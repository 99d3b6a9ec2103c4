"""Platens: an edge that moves as one in a component under a given resultant force (a
loading plate, a stiff beam held from rotating). Solved by superposition on a bonded model
and as one more unknown of the pair system with contact."""

import numpy as np
import pytest

import decm_fast as d
from decm_fast.scene import SceneError

F, E, T = -2.0e4, 1.0e9, 0.1  # the platen's force (N), modulus, thickness


def block(top, interfaces=(), method="monolithic", stiff_left=1.0, steps=1):
    """A 0.2 x 0.2 m block of 2 x 2 elements on rollers (and one point held in x), loaded
    on top by ``top``; the left column ``stiff_left`` times stiffer."""
    override = (d.ElementOverride(material="stiff", cols=(0,)),) \
        if stiff_left != 1.0 else ()
    return d.Scene(
        name="platen", grid=d.Grid(rows=2, cols=2, size=(0.1, 0.1)),
        mesh=d.MeshOptions(size=0.02),
        materials={"m": d.Material(E=E, nu=0.2), "stiff": d.Material(E=stiff_left * E, nu=0.2)},
        elements=d.Elements(material="m", override=override),
        analysis=d.Analysis(thickness=T), interfaces=tuple(interfaces),
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",))),
        loads=tuple(top), steps=d.Steps(steps), solver=d.SolverOptions(method=method))


def top_uy(res):
    nodes = res.model.mesh.edge_nodes["top"]
    return res.displacement.reshape(-1, 2)[nodes, 1]


PLATEN = d.Load(kind="platen", edge="top", value={"y": F})
STICKING = d.Interface(between="all", kind="contact", friction=10.0)


@pytest.mark.parametrize("method", ["monolithic", "decm-fast"])
@pytest.mark.parametrize("interfaces", [(), (STICKING,)], ids=["bonded", "contact"])
def test_a_platen_on_a_uniform_block_gives_the_uniform_compression(method, interfaces):
    res = d.solve(block([PLATEN], interfaces, method))
    # plane stress, free sides: the strain F / (E W t) throughout
    assert np.abs(top_uy(res) / (F * 0.2 / (E * 0.2 * T)) - 1).max() < 1e-9
    reactions = res.step_table()[-1]["reactions"]
    assert reactions["top"][1] == pytest.approx(F, rel=1e-9)
    assert reactions["bottom"][1] == pytest.approx(-F, rel=1e-9)


@pytest.mark.parametrize("interfaces", [(), (STICKING,)], ids=["bonded", "contact"])
def test_a_platen_keeps_its_edge_level_on_an_uneven_block(interfaces):
    """The left column ten times stiffer: a uniform traction would tilt the top; the platen
    moves it as one, and the displacement control at that motion gives the same field."""
    res = d.solve(block([PLATEN], interfaces, stiff_left=10.0))
    uy = top_uy(res)
    assert np.ptp(uy) <= 1e-12 * abs(uy).max()
    traction = d.solve(block([d.Load(kind="traction", edge="top", value=(0.0, F / (0.2 * T)))],
                             interfaces, stiff_left=10.0))
    assert np.ptp(top_uy(traction)) > 0.1 * abs(uy).max()  # the traction tilts it
    held = d.solve(block([d.Load(kind="displacement", edge="top", value={"y": uy[0]})],
                         interfaces, stiff_left=10.0))
    assert held.step_table()[-1]["reactions"]["top"][1] == pytest.approx(F, rel=1e-9)
    assert np.abs(held.displacement - res.displacement).max() <= 1e-9 * abs(uy).max()


def test_the_pair_system_platen_equals_the_bonded_one_while_every_pair_holds():
    """Cohesive joints far stronger than the load: the platen is an unknown of the pair
    system, and the field is the bonded superposition's."""
    strong = d.Interface(between="all", kind="cohesive", friction=0.5, tensile_strength=1e12,
                         shear_strength=1e12)
    bonded = d.solve(block([PLATEN], stiff_left=10.0, steps=2))
    contact = d.solve(block([PLATEN], (strong,), stiff_left=10.0, steps=2))
    assert contact.step_table()[-1]["counts"]["bonded"] == len(contact.contact.pairs)
    # the relaxed sides carry twin copies of their nodes: compare what both have
    assert top_uy(contact)[0] == pytest.approx(top_uy(bonded)[0], rel=1e-9)
    assert np.ptp(top_uy(contact)) <= 1e-12 * abs(top_uy(contact)[0])
    assert contact.umax == pytest.approx(bonded.umax, rel=1e-9)
    ux = [np.sort(r.displacement.reshape(-1, 2)[r.model.mesh.edge_nodes["bottom"], 0])
          for r in (bonded, contact)]
    assert np.abs(ux[1][[0, -1]] - ux[0][[0, -1]]).max() <= 1e-9 * bonded.umax


@pytest.mark.parametrize("settle", ["align", "newton"])
def test_a_block_pressed_by_a_platen_slides_at_mu_times_its_force(settle):
    """A block on a frictional bed under a platen's force, its top pushed along x: it
    slides at H = mu |F|, and the platen stays level while it does."""
    mu = 0.4
    scene = d.Scene(
        name="slide", grid=d.Grid(rows=2, cols=1, size=(0.05, 0.05)),
        mesh=d.MeshOptions(size=0.005), materials={"m": d.Material(E=2e7, nu=0.3)},
        elements=d.Elements(material="m"), analysis=d.Analysis(thickness=T),
        interfaces=(d.Interface(between="rows", kind="contact", friction=mu),),
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="platen", edge="top", value={"y": -500.0}, constant=True),
               d.Load(kind="displacement", edge="top", value={"x": 4e-3})),
        steps=d.Steps(10), solver=d.SolverOptions(method="monolithic", contact=settle))
    res = d.solve(scene)
    H = np.array([-row["reactions"]["bottom"][0] for row in res.step_table()])
    assert np.abs(H[-3:] / (mu * 500.0) - 1).max() < 1e-6
    for row in res.step_table():
        assert row["reactions"]["top"][1] == pytest.approx(-500.0, rel=1e-9)
    uy = top_uy(res)
    assert np.ptp(uy) <= 1e-9 * np.abs(res.displacement).max()


def test_a_platen_with_an_effective_law_is_refused_by_name():
    law = d.Law(kind="effective", strain=[0.0, 1e-3, 3e-3], stress=[0.0, 1e6, 1.5e6])
    with pytest.raises(SceneError, match=r"loads\[0\]\.kind.*effective law"):
        d.Scene(**{**block([PLATEN]).__dict__,
                   "materials": {"m": d.Material(E=1e9, nu=0.2, law=law),
                                 "stiff": d.Material(E=1e9, nu=0.2)}})
