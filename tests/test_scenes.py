"""Every shipped scene runs, with its key numbers pinned as regressions."""

from pathlib import Path

import numpy as np
import pytest

import decm_fast as d
from decm_fast.cli import DEMO_SCENE

SCENES = Path(__file__).parent.parent / "scenes"

# scene: DOFs, outer cycles of decm at tol 1e-8 (None: decm diverges), umax of the
# monolithic solve (m), distinct meshes. Measured on this code; a change is a regression
# unless explained.
PINNED = {
    "paper_1x3": (1808, 1, 2.2982979890796216e-04, 1),
    "paper_3x3": (5276, 37, 4.018735379047969e-04, 1),
    "paper_3x3_inclusions": (10334, 37, 3.435028265999649e-04, 1),
    "paper_6x4_axial": (27410, 50, 1.1227888950615767e-04, 1),
    "cantilever_fig27": (7838, 38, 1.6953191180377808e-03, 3),
    "hard_contrast_1e6": (10334, 37, 3.4341218198480773e-04, 1),
    "hard_touching_inclusions": (25232, None, 1.1944141710259187e-04, 1),
}

# contact scenes, solved by their own method: DOFs (pair copies included), twin pairs, the
# pairs in each state at the last step, umax at the last step (m), contact iterations summed
# over the steps
PINNED_CONTACT = {
    "contact_friction_blocks": (864, 11, {"slip": 6, "open": 5}, 1.5072068785599903e-03, 97),
    "contact_eccentric_block": (1254, 13, {"stick": 4, "open": 9}, 4.2567087825505566e-04, 13),
    # since a slipping pair's force is held within mu times its normal force at every change
    # (settle.py): the wall settles two pairs at the friction limit as slipping (85 stick and
    # 67 slip before, umax 2.06876493276e-04, 2e-9 from now) in 345 iterations, not 340; the
    # tiles take 308, not 336
    "contact_masonry_wall": (5580, 156, {"stick": 83, "slip": 69, "open": 4},
                             2.0687649286119805e-04, 345),
    # since each cohesive pair carries its own tributary length (Pairs.length gave some pairs
    # another's: 71 bonded, 58 open and debonded, umax 1.2319417e-05 in 308 iterations
    # before): the strengths per pair changed, so more of the tile/base interface debonds
    "cohesive_tiles_thermal": (10370, 129, {"bonded": 59, "open": 70, "debonded": 70},
                               1.2320147427998e-05, 350),
}


# crack scenes, solved by their own method: cracks, increments, the load factor of the first
# onset, what it was (a tip growing or a nucleation) and where, every tip at the end, the
# first increment's kink (deg), nodes of the last mesh. A path is sensitive to round-off
# (the mesh follows the path, and the next step's field the mesh): a change of the solver
# at the level of its tolerance moves the ends of a long path by a fraction of r, so the tips
# are pinned to r / 2 and the nodes to 2%; the onset comes before any growth and is exact.
PINNED_CRACK = {
    "crack_notched_beam": (1, 0, 0.62646428798, "tip", [2.2, 0.5], [[2.2, 0.5]], None, 3865),
    "crack_inclined_plate": (1, 54, 0.38794843579, "tip", [0.0670711, 0.0670711],
                             [[0.0, 0.0533726], [0.12, 0.0664646]], -46.3943, 784),
    "crack_plate_hole": (2, 44, 0.43901302603, "nucleation", [0.0852598, 0.0760105],
                         [[0.15, 0.0760655], [0.0, 0.0740312]], 0.0, 1016),
    "crack_paper_6x4_axial": (0, 0, 0.30886387783, "nucleation", [0.0749657, 0.0888405],
                              [], None, 13705),
    "crack_paper_3x3_shear": (0, 0, 0.05934043040, "nucleation", [0.0006944, 0.0020833],
                              [], None, 5167),
    "crack_inclusion_debond": (2, 13, 0.66545876022, "nucleation", [0.0759386, 0.0869261],
                               [[0.0844386, 0.0823691], [0.0668304, 0.0837549],
                                [0.0676797, 0.0655197], [0.0831696, 0.0662451]], None, 7488),
    "crack_wing_compression": (1, 11, 0.50825010954, "tip", [0.0608579, 0.0608579],
                               [[0.0628321, 0.0369588], [0.0874920, 0.1090492]], 51.5157,
                               3671),
}


# scenes with effective laws, solved by their own method: DOFs, umax at the last step (m),
# secant iterations per step, the smallest E_s / E, the base reaction [Rx, Ry] (N/m)
PINNED_LAW = {
    "law_3x3_compression": (5882, 4.50111097397076e-04, [13, 17, 19], 0.220915012891148,
                            [-21267.3527, 6303741.736]),
}


# explicit dynamic scenes: DOFs, time steps, the stable step dt_crit (s), the first probe's
# [ux, uy] at the end (m), the kinetic energy at the end (J)
PINNED_DYNAMIC = {
    "dynamics_cantilever": (2626, 45080, 9.859048784756334e-07,
                            [-2.4412872581368843e-08, -0.00233115927062062], 9.526747354631418),
    "dynamics_impact": (2524, 312, 2.853636931682394e-07,
                        [2.193050412232619e-05, 6.018234403386325e-09], 0.915538708320995),
}


# cracking scenes under the opening control ([steps] control): DOFs, steps, the peak's step
# (1-based), its load factor, the reaction there (N), the least elongation after it (m) and
# the energy the faces dissipated (J)
PINNED_CONTROLLED = {
    "crack_cohesive_snap_back": (790, 60, 18, 0.3, 3.0e5, 2.082201866106994e-08, 3.0e-3),
}


def test_every_shipped_scene_is_pinned():
    assert sorted(p.stem for p in SCENES.glob("*.toml")) == sorted(
        PINNED | PINNED_CONTACT | PINNED_CRACK | PINNED_LAW | PINNED_DYNAMIC | PINNED_CONTROLLED)


@pytest.mark.parametrize("name", sorted(PINNED_CONTROLLED))
def test_shipped_controlled_scene(name):
    dofs, steps, peak, factor, force, least, spent = PINNED_CONTROLLED[name]
    res = d.solve(d.load_scene(SCENES / f"{name}.toml"))
    model = res.steps[-1].model
    right = np.flatnonzero(np.isclose(model.mesh.points[:, 0], model.mesh.points[:, 0].max()))
    F = np.array([s.model.reactions(s.u, s.loads)[2 * right].sum() for s in res.steps])
    u = np.array([s.u[2 * right[0]] for s in res.steps])
    assert res.dofs == dofs and len(res.steps) == steps
    k = int(np.argmax(F))
    assert k + 1 == peak and res.steps[k].factor == pytest.approx(factor, rel=1e-9)
    assert F[k] == pytest.approx(force, rel=1e-9)
    # past the peak the elongation falls back to the crack's opening: the snap-back
    assert u[k:].min() == pytest.approx(least, rel=1e-6)
    assert res.run.cracks.cohesive[-1].dissipated == pytest.approx(spent, rel=1e-9)


@pytest.mark.parametrize("name", sorted(PINNED_DYNAMIC))
def test_shipped_dynamic_scene(name):
    dofs, steps, dt_crit, u_probe, kinetic = PINNED_DYNAMIC[name]
    res = d.solve(d.load_scene(SCENES / f"{name}.toml"))
    assert isinstance(res, d.DynamicResult)
    assert res.dofs == dofs and res.history.steps == steps
    assert res.dt_crit == pytest.approx(dt_crit, rel=1e-9)
    np.testing.assert_allclose(res.probes.displacement[-1, 0], u_probe, rtol=1e-6,
                               atol=1e-9 * np.abs(u_probe).max())
    assert res.history.kinetic[steps - 1] == pytest.approx(kinetic, rel=1e-6)
    assert res.history.final_gap < 1e-10


@pytest.mark.parametrize("name", sorted(PINNED_LAW))
def test_shipped_law_scene(name):
    dofs, umax, iterations, least, base = PINNED_LAW[name]
    res = d.solve(d.load_scene(SCENES / f"{name}.toml"))
    model = res.model
    assert model.n_dofs == dofs and res.umax == pytest.approx(umax, rel=1e-9)
    # the iteration counts may move by one where a stopping test lands on its tolerance
    assert np.abs(np.subtract([s.iterations for s in res.steps], iterations)).max() <= 1
    assert min(model.secant_ratio(e).min() for e in range(model.n_elements)) == \
        pytest.approx(least, rel=1e-6)
    assert res.reaction_resultants()["bottom"] == pytest.approx(base, rel=1e-8)


def on_polyline(points, q) -> float:
    """The distance from the point ``q`` to the polyline through ``points``."""
    a, b = np.asarray(points[:-1]), np.asarray(points[1:])
    ab = b - a
    t = np.clip(((q - a) * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-300), 0, 1)
    return float(np.hypot(*(a + t[:, None] * ab - q).T).min())


@pytest.mark.parametrize("name", sorted(PINNED_CRACK))
def test_shipped_crack_scene(name):
    n_cracks, n_inc, onset, kind, where, tips, kink, nodes = PINNED_CRACK[name]
    res = d.solve(d.load_scene(SCENES / f"{name}.toml"))
    cr = res.run.cracks
    r = cr.radius
    assert len(cr.cracks) == n_cracks and abs(len(cr.history.increments) - n_inc) <= 2
    first = cr.onsets[0]
    assert first.factor == pytest.approx(onset, rel=1e-8)
    assert first.kind == kind and np.allclose(first.point, where, rtol=0, atol=1e-6)
    branches = [b for c in cr.cracks for b in c.branches]
    pinned = np.reshape(tips, (-1, 2))
    assert len(branches) == len(pinned)
    for b, tip in zip(branches, pinned):
        # the pinned tip lies within r / 2 of the path or of its continuation by one
        # increment, and the path ends within 1.5 r of it: a last increment whose d is
        # within a few per cent of zero grows with one build and not with another
        # (crack_wing_compression, whose last increment sees d = -32 kPa on one build and
        # +119 kPa on another: 12 increments on an AMD EPYC, 11 where it was pinned, 10 with
        # numpy 2.4.6 and scipy 1.17.1, the lower tip one increment short)
        points = np.asarray(b.points)
        heading = (points[-1] - points[-2]) / np.hypot(*(points[-1] - points[-2]))
        ahead = np.vstack([points, points[-1] + cr.increment * heading])
        assert on_polyline(ahead, tip) <= r / 2, (b.tip, tip)
        assert np.hypot(*(b.tip - tip)) <= 1.5 * r, (b.tip, tip)
    if kink is not None:
        assert np.degrees(cr.history.increments[0].kink) == pytest.approx(kink, abs=1e-3)
    # the tip's fine mesh moves with every increment (some 80 nodes more each on the wing
    # cracks): 2% more for each increment more or fewer than where it was pinned
    extra = abs(len(cr.history.increments) - n_inc)
    assert res.model.mesh.n_nodes == pytest.approx(nodes, rel=0.02 * (1 + extra))
    # every increment meshed again one element, or two where the change reached a side
    assert all(1 <= len(i.elements) <= 2 for i in cr.history.increments)
    scene = res.scene
    if name == "crack_plate_hole":
        # the first crack starts at the hole's edge where the hoop stress peaks (Kirsch:
        # level with the centre, on the sides across the load), within a contour edge
        hole = scene.inclusions[0]
        centre = np.array(hole.center) + scene.grid.origin(1, 1)
        rel = first.point - centre
        h = scene.mesh.inclusion_size
        assert abs(abs(rel[0]) - hole.radius) < h and abs(rel[1]) < h
    if name == "crack_paper_6x4_axial":
        # in the matrix right above or below an inclusion (the paper's conclusions)
        inc = scene.inclusions[0]
        x0, y0 = first.point
        cx = (x0 // 0.05) * 0.05 + inc.center[0]
        cy = (y0 // 0.05) * 0.05 + inc.center[1]
        h = scene.mesh.inclusion_size
        assert abs(x0 - cx) < h and inc.radius < abs(y0 - cy) < inc.radius + 2 * h


def test_notched_beam_cracks_at_the_toughness_of_its_fracture_energy():
    """SENB, a/W = 0.5, S = 4W: with r from G_F the notch starts to crack at the load that
    K_Ic = sqrt(E G_F) gives through the ASTM E399 calibration, within 5%."""
    scene = d.load_scene(SCENES / "crack_notched_beam.toml")
    res = d.solve(scene, method="monolithic")
    mat = scene.materials["mortar"]
    K_Ic = np.sqrt(mat.E * mat.G_F)
    W, S, B, x = 1.0, 4.0, scene.analysis.thickness, 0.5
    f = 3 * np.sqrt(x) * (1.99 - x * (1 - x) * (2.15 - 3.93 * x + 2.7 * x * x)) / (
        2 * (1 + 2 * x) * (1 - x) ** 1.5)
    P_astm = K_Ic * B * W**1.5 / (S * f)
    assert f == pytest.approx(2.663, abs=1e-3) and P_astm == pytest.approx(72.73e3, rel=1e-3)
    P = 120e3 * res.run.cracks.peak.factor
    assert abs(P / P_astm - 1) < 0.05


@pytest.mark.parametrize("name", sorted(PINNED_CONTACT))
def test_shipped_contact_scene(name):
    dofs, n_pairs, counts, umax, iterations = PINNED_CONTACT[name]
    scene = d.load_scene(SCENES / f"{name}.toml")
    res = d.solve(scene, check=False)
    assert res.dofs == dofs and len(res.contact.pairs) == n_pairs
    steps = res.step_table()
    assert len(steps) == scene.steps.count and steps[-1]["factor"] == 1.0
    assert {k: v for k, v in steps[-1]["counts"].items() if v} == counts
    assert res.umax == pytest.approx(umax, rel=1e-6)
    # the pair-at-a-time alignment changes one pair per iteration: a change in the count is a
    # change in the path, to be explained
    assert abs(sum(s["iterations"] for s in steps) - iterations) <= 2
    # every step balances: the reactions on the held edges cancel the applied loads
    for s, st in zip(steps, res.steps):
        applied = res.model.global_load(st.loads).reshape(-1, 2).sum(0)
        total = np.sum(list(s["reactions"].values()), axis=0)
        assert np.allclose(total, -applied, rtol=0, atol=1e-6 * max(np.abs(total).max(), 1.0))


@pytest.mark.parametrize("name", sorted(PINNED))
def test_shipped_scene(name):
    dofs, cycles, umax, distinct = PINNED[name]
    scene = d.load_scene(SCENES / f"{name}.toml")
    assert scene.name == name
    ref = d.solve(scene, method="monolithic")
    assert ref.dofs == dofs
    assert ref.model.mesh.n_distinct == distinct
    # contrast 1e6 makes the stiffness condition number about 1e10: round-off moves its
    # displacements at 1e-8 when the summation order changes
    pin = 1e-7 if name == "hard_contrast_1e6" else 1e-9
    assert ref.umax == pytest.approx(umax, rel=pin)
    # equilibrium: the support reactions balance the applied loads (to the round-off of
    # K u, whose terms reach 1e10 N inside the 1e13 Pa inclusions of hard_contrast_1e6)
    applied = ref.model.global_load(ref.model.loads()).reshape(-1, 2).sum(0)
    reaction = np.sum(list(ref.reaction_resultants().values()), axis=0)
    assert np.allclose(reaction, -applied, rtol=0, atol=1e-7 * np.abs(applied).max())
    if cycles is None:
        with pytest.raises(d.ConvergenceError) as err:
            d.solve(scene, method="decm")
        assert err.value.reason == "diverged"
        assert err.value.history.rows[0].gaps
        return
    res = d.solve(scene, method="decm", tol=1e-8, check=False)
    assert abs(res.iterations - cycles) <= 1
    err = np.abs(res.displacement - ref.displacement).max() / np.abs(ref.displacement).max()
    assert err < 10 * 1e-8
    assert res.umax == pytest.approx(umax, rel=1e-7)


def test_paper_1x3_row_cycles_and_load_path():
    res = d.solve(d.load_scene(SCENES / "paper_1x3.toml"), check=False)
    # one row: one left-to-right-to-left stabilisation, about 0.5^k, 27 cycles to 1e-8
    assert res.iterations == 1
    assert 24 <= res.history.rows[0].inner <= 30
    # the load point moves most, in the load direction
    n = res.model.mesh.hard_nodes[(0.0, 0.05)]
    assert np.argmax(np.linalg.norm(res.displacement, axis=1)) == n
    assert res.displacement[n, 0] > 0


def test_demo_is_the_paper_shear_scene_with_the_safe_radius():
    scene = d.load_scene(d.shipped_scene(DEMO_SCENE))
    assert scene.name == "paper_3x3_inclusions"
    (inc,) = scene.inclusions
    assert inc.radius == 0.0125 and inc.center == (0.025, 0.025)
    assert scene.materials["stiff"].E / scene.materials["matrix"].E == pytest.approx(1000.0)
    assert [ld.kind for ld in scene.loads] == ["point"]
    assert scene.loads[0].at == (0.0, 0.15) and scene.loads[0].force == (500.0, 0.0)


def test_shipped_scene_lookup_error_lists_names():
    with pytest.raises(d.SceneError, match="paper_1x3"):
        d.shipped_scene("no_such_scene")
