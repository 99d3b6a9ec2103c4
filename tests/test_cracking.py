"""Crack propagation (Section 2.2, Fig. 32): the criterion on real fields, straight mode I
paths, the mixed-mode kink against MTS and the exact field, nucleation at f_t, one element
per increment through the solver protocol, and the errors a run must raise."""

import math
import re

import numpy as np
import pytest

import decm_fast as d
from decm_fast import kernels as K
from decm_fast.fracture import leon_a
from decm_fast.fracture.tips import check_tip
from decm_fast.mesh import build_mesh
from decm_fast.mesh.cracks import CrackLayout, split_crack_nodes
from decm_fast.model import Model
from decm_fast.solvers import MonolithicSolver

CONCRETE = d.Material(E=3e10, nu=0.2, f_t=3e6, f_c=30e6)


def strip(rule="pole", method="monolithic", notch=0.02, top=None, supports=None, **fracture):
    """A strip 0.1 m wide and 0.2 m tall pulled along y by its top edge (displacement
    control), with an edge notch at mid-height from the left, on a 3 x 2 grid: the notch
    line runs inside the middle row and crosses the vertical side at x = 0.05."""
    W, H = 0.1, 0.2
    cracks = (d.Crack(start=(0.0, 0.1), end=(notch, 0.1)),) if notch else ()
    return d.Scene(
        grid=d.Grid(rows=3, cols=2, size=(W / 2, H / 3)), mesh=d.MeshOptions(size=0.01),
        materials={"concrete": CONCRETE}, elements=d.Elements(material="concrete"),
        supports=supports or (d.Support(edge="bottom", fix=("y",)),
                              d.Support(point=(0.0, 0.0), fix=("x",)),
                              d.Support(point=(0.0, H), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value=top or {"y": 2e-5}),),
        steps=d.Steps(count=8),
        fracture=d.Fracture(direction=rule, tip_radius=0.005, **fracture),
        cracks=cracks, solver=d.SolverOptions(method=method, check=False))


def deviation_deg(path, y0, x0):
    """How far the path beyond x0 leaves the line y = y0, as angles (deg): its largest
    offset over the length it runs, and the slope of the straight line fitted to it."""
    p = path[path[:, 0] >= x0 - 1e-12]
    run = p[:, 0].max() - x0
    offset = np.degrees(np.arctan2(np.abs(p[:, 1] - y0).max(), run))
    slope = np.degrees(np.arctan(np.polyfit(p[:, 0], p[:, 1], 1)[0]))
    return float(max(offset, abs(slope)))


@pytest.mark.parametrize("rule", ["pole", "hoop"])
def test_mode_one_runs_straight(rule):
    res = d.solve(strip(rule, nucleation=False))
    (crack,) = res.run.cracks.cracks
    (branch,) = crack.branches
    path = branch.path()
    assert branch.stopped == "boundary" and path[-1, 0] == pytest.approx(0.1)
    # the path deviates from the notch line by under 1 degree over the whole width
    assert deviation_deg(path, 0.1, 0.02) < 1.0
    # the increment is r / 2 by default, and every increment meshed one element again, or
    # two where the tip zone reached the side between them
    steps = np.linalg.norm(np.diff(path[1:], axis=0), axis=1)
    assert np.all(steps <= 0.0025 + 0.0005 + 1e-12)  # a tip pushed past a side: r / 10 more
    incs = res.run.cracks.history.increments
    assert all(1 <= len(i.elements) <= 2 for i in incs)
    assert {e for i in incs for e in i.elements} == {2, 3}  # the middle row only


def test_decm_fast_follows_the_monolithic_path_one_element_at_a_time():
    mono = d.solve(strip("hoop", nucleation=False))
    fast = d.solve(strip("hoop", "decm-fast", nucleation=False))
    pm = mono.run.cracks.cracks[0].branches[0].path()
    pf = fast.run.cracks.cracks[0].branches[0].path()
    assert len(pm) == len(pf)
    # the same path within a tenth of the tip radius (the meshes follow the paths, so
    # round-off differences of the solvers move the later vertices a little)
    assert np.abs(pm - pf).max() < 0.1 * 0.005
    for inc in fast.run.cracks.history.increments:
        # decm-fast factorizes only the elements meshed again, one type each
        assert inc.factorizations == len(inc.elements)
    # the monolithic reference refactorizes its one matrix per increment
    assert all(i.factorizations == 1 for i in mono.run.cracks.history.increments)


def square_grid(method):
    """A 3 x 3 grid of square elements, clamped base, an edge crack in the middle row."""
    L = 0.05
    return d.Scene(
        grid=d.Grid(rows=3, cols=3, size=(L, L)), mesh=d.MeshOptions(size=0.005),
        materials={"matrix": d.Material(E=2e7, nu=0.3, f_t=2e4, f_c=2e5)},
        supports=(d.Support(edge="bottom"), d.Support(point=(0.0, 3 * L), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value={"y": 3e-4}),),
        cracks=(d.Crack(start=(0.0, 0.07), end=(0.03, 0.07)),),
        fracture=d.Fracture(direction="hoop", tip_radius=0.004, increment=0.004,
                            nucleation=False, max_increments=40),
        steps=d.Steps(count=3), solver=d.SolverOptions(method=method, tol=1e-10, check=False))


def test_every_method_gives_the_same_path_and_curve():
    runs = {m: d.solve(square_grid(m)) for m in ("monolithic", "decm-direct", "decm-fast")}
    ref = runs["monolithic"]
    p_ref = ref.run.cracks.cracks[0].branches[0].path()
    for m, res in runs.items():
        cr = res.run.cracks
        # the onset comes before any growth: the same to the solvers' tolerance
        assert cr.onsets[0].factor == pytest.approx(ref.run.cracks.onsets[0].factor, rel=1e-8)
        p = cr.cracks[0].branches[0].path()
        assert len(p) == len(p_ref) and np.abs(p - p_ref).max() < 0.1 * cr.radius, m
        # the load-displacement curve: the peak (the onset; the crack then cuts through in
        # that step) and the driven edge's reaction at every step, zero to round-off after
        peak = res.summary()["cracks"]["peak"]
        peak_ref = ref.summary()["cracks"]["peak"]
        assert peak["reaction"] == pytest.approx(peak_ref["reaction"], rel=1e-6)
        assert abs(peak_ref["reaction"]) > 1e3
        for a, b in zip(res.step_table(), ref.step_table()):
            assert a["reactions"]["top"][1] == pytest.approx(
                b["reactions"]["top"][1], rel=1e-3, abs=1e-6 * abs(peak_ref["reaction"]))


def test_the_paper_scheme_reports_its_divergence_on_a_cracked_grid():
    # a cracked element is far softer than its neighbours: the faithful scheme's error map
    # leaves its contraction range (numerics.md section 2), and it says so
    with pytest.raises(d.ConvergenceError) as info:
        d.solve(square_grid("decm"))
    assert info.value.reason == "diverged"


def test_uniform_strip_nucleates_at_the_tensile_strength():
    scene = strip("pole", notch=None, top={"y": 3e-5})
    res = d.solve(scene)
    cr = res.run.cracks
    (onset,) = cr.onsets
    # the load at onset: f_t times the cross-section (0.1 m x 1 m)
    r = onset.model.reactions(onset.u, onset.model.loads(onset.factor))
    top_nodes = onset.model.mesh.edge_nodes["top"]
    load = r[2 * top_nodes + 1].sum()
    assert load == pytest.approx(3e6 * 0.1, rel=0.01)
    # a uniform field nucleates in the middle of the strip, not at a corner
    (crack,) = cr.cracks
    assert crack.origin == "nucleation"
    mid = crack.seed.mean(axis=0)
    assert abs(mid[1] - 0.1) < 0.01 and abs(mid[0] - 0.05) < 0.01
    # normal to sigma_1 (along y): horizontal
    t = crack.seed[1] - crack.seed[0]
    assert abs(t[1]) < 1e-9 * abs(t[0])


def test_max_increments_raises_with_the_history():
    with pytest.raises(d.ConvergenceError) as info:
        d.solve(strip("pole", nucleation=False, max_increments=3))
    assert info.value.reason == "max_increments"
    assert len(info.value.history.increments) == 3


def test_a_piece_cut_free_is_a_named_mechanism():
    # the top edge driven along y only, nothing else holding the upper part along x
    scene = strip("pole", nucleation=False, supports=(d.Support(edge="bottom", fix=("y",)),
                                                      d.Support(point=(0.0, 0.0), fix=("x",))))
    with pytest.raises(d.ConvergenceError, match="mechanism") as info:
        d.solve(scene)
    assert info.value.reason == "unrestrained"
    # the upper piece, from the crack up
    lo, hi = map(float, re.search(r"y ([0-9.e-]+)\.\.([0-9.e-]+) m", str(info.value)).groups())
    assert lo == pytest.approx(0.1, abs=0.002) and hi == pytest.approx(0.2)


def cut_strip(loose_pieces, method="monolithic"):
    """The strip cut across twice, at y = 0.06 and 0.14 m (initial cracks, nothing grows),
    pulled by its top edge and pushed along x by a body force: the middle piece, on open
    faces, has nothing to hold it."""
    import dataclasses

    s = strip(method=method, notch=0.0, nucleation=False, loose_pieces=loose_pieces)
    return dataclasses.replace(
        s, cracks=(d.Crack(start=(0.0, 0.06), end=(0.1, 0.06)),
                   d.Crack(start=(0.0, 0.14), end=(0.1, 0.14))), steps=d.Steps(count=2),
        loads=s.loads + (d.Load(kind="body", value=(1e4, 0.0)),))


def test_a_loose_piece_stops_the_run_by_default():
    from decm_fast.analysis.free_pieces import LoosePiece

    scene = cut_strip("stop")
    with pytest.raises(LoosePiece, match="mechanism") as info:
        d.solve(scene)
    assert "y 0.06..0.14 m" in str(info.value)
    # the contact solve names the pair that let the piece go: a copy of it is on the piece
    from decm_fast.analysis.cracking import crack_mesh
    from decm_fast.fracture.setup import FractureSetup
    from decm_fast.mesh.cracks import triangle_pieces

    # the same mesh, rebuilt
    gm = crack_mesh(scene, FractureSetup.of(scene).initial_cracks(scene)).mesh
    _, piece = triangle_pieces(gm.triangles, gm.n_nodes)
    middle = piece[np.argmin(np.abs(gm.points[:, 1] - 0.1))]
    assert len(info.value.nodes) == 2 and middle in piece[list(info.value.nodes)]


@pytest.mark.parametrize("method", ["monolithic", "decm-fast"])
def test_a_loose_piece_comes_off_and_the_run_goes_on(method):
    res = d.solve(cut_strip("remove", method))
    cr = res.run.cracks
    # it came off at the first step, named; the cracks opened, and nothing carries the pull
    assert [r.step for r in cr.removals] == [1]
    assert "y 0.06..0.14 m" in cr.removals[0].pieces[0]
    top = res.reaction_resultants()["top"]
    assert abs(top[1]) < 1e-9 * 3e10 * 2e-5 / 0.2 * 0.1
    gm = res.model.mesh
    mid = (gm.points[:, 1] > 0.06 + 1e-9) & (gm.points[:, 1] < 0.14 - 1e-9)
    u = res.steps[-1].u.reshape(-1, 2)
    assert (u[mid] == 0).all() and res.model.fixed.reshape(-1, 2)[mid].all()
    # the top piece follows its edge, carrying nothing along it
    assert np.allclose(u[gm.points[:, 1] > 0.14 + 1e-9, 1], 2e-5, rtol=1e-9)


def test_a_loose_piece_that_carries_the_load_cannot_come_off():
    # the strip of the mechanism test: the upper piece holds the driven edge
    scene = strip("pole", nucleation=False, loose_pieces="remove",
                  supports=(d.Support(edge="bottom", fix=("y",)),
                            d.Support(point=(0.0, 0.0), fix=("x",))))
    with pytest.raises(d.ConvergenceError, match="mechanism"):
        d.solve(scene)


# ------------------------------------------------------------------ the criterion on a field
def inclined_plate(beta_deg, r_over_a=0.02):
    """A centre crack 2a at beta to the load axis (y) in a plate 20a wide, uniaxial tension;
    the mesh, model and monolithic field."""
    import westergaard as W

    a, L, sigma = 0.01, 0.2, 1e6
    scene = d.Scene(grid=d.Grid(rows=3, cols=3, size=(L / 3, L / 3)),
                    mesh=d.MeshOptions(size=0.01), materials={"concrete": CONCRETE},
                    elements=d.Elements(material="concrete"),
                    supports=(d.Support(point=(0.0, 0.0), fix=("x", "y")),
                              d.Support(point=(L, 0.0), fix=("y",))),
                    loads=(d.Load(kind="traction", edge="top", value=(0.0, sigma)),
                           d.Load(kind="traction", edge="bottom", value=(0.0, -sigma))),
                    solver=d.SolverOptions(method="monolithic", check=False))
    psi = math.radians(90.0 - beta_deg)
    t = np.array([math.cos(psi), math.sin(psi)])
    c = np.array([L / 2, L / 2])
    r = r_over_a * a
    lay = CrackLayout(lines=(np.array([c - a * t, c + a * t]),),
                      tips=np.array([c - a * t, c + a * t]), tip_size=r / 10,
                      tip_zone=1.2 * r, line_size=r / 5)
    gm = build_mesh(scene, lay)
    gm, _ = split_crack_nodes(gm, gm.crack_edges)
    model = Model(scene, gm)
    u = MonolithicSolver(model, scene.solver).solve(model.loads(), model.prescribed())
    _, B = K.triangle_operators(gm.points, gm.triangles)
    index, D = model.triangle_constitutive()
    stress = K.triangle_stresses(gm.triangles, B, index, D, u, np.zeros((gm.n_triangles, 3)))
    return dict(gm=gm, stress=stress, tip=c + a * t, heading=psi, r=r, a=a, sigma=sigma,
                W=W, beta=beta_deg)


def kink(p, rule):
    f_t = np.array([CONCRETE.f_t])
    a = np.array([leon_a(CONCRETE.f_t, CONCRETE.f_c)])
    gm = p["gm"]
    return check_tip(p["tip"], p["heading"], p["r"], 12, rule, gm.points, gm.triangles,
                     p["stress"], gm.tri_material, f_t, a)


@pytest.fixture(scope="module")
def plate45():
    return inclined_plate(45.0)


def test_hoop_rule_kinks_as_mts_at_45_degrees(plate45):
    W = plate45["W"]
    KI, KII, _ = W.sifs(1.0, *W.crack_frame_load(45.0, 0.0))
    mts = W.mts_angle(KI, KII)
    assert mts == pytest.approx(-53.13, abs=0.01)
    got = math.degrees(kink(plate45, "hoop").kink)
    assert abs(got - mts) < 4.0


def test_pole_rule_matches_the_same_rule_on_the_exact_field(plate45):
    """The pole rule on the finite element field against the pole rule applied to the
    Westergaard stresses at the same polygon's vertices (the rule is not MTS)."""
    W, p = plate45["W"], plate45
    chk = kink(p, "pole")
    # exact stresses at the polygon vertices (crack frame, then global)
    a, r, sigma = p["a"], p["r"], p["sigma"]
    Sx, Sy, Txy = W.crack_frame_load(45.0, 0.0)
    phi = 2 * np.pi * np.arange(12) / 12
    z = a + r * np.exp(1j * phi)
    sx, sy, sxy = W.stresses(z, a, Sx, Sy, Txy)
    rot = p["heading"]
    c, s = math.cos(rot), math.sin(rot)
    R = np.array([[c, -s], [s, c]])
    S = np.einsum("ij,njk,lk->nil", R, np.stack([np.stack([sx, sxy], -1),
                                                np.stack([sxy, sy], -1)], 1), R)
    exact = sigma * np.column_stack([S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]])
    # the exact field on a one-triangle-per-vertex mesh: each vertex its own triangle
    tri = np.arange(36).reshape(12, 3)
    pts = np.repeat(chk.vertices, 3, axis=0) + np.tile([[-1e-7, -1e-7], [1e-7, -1e-7],
                                                        [0.0, 1e-7]], (12, 1))
    ref = check_tip(p["tip"], p["heading"], r, 12, "pole", pts, tri, exact,
                    np.zeros(12, dtype=np.int64), np.array([CONCRETE.f_t]),
                    np.array([leon_a(CONCRETE.f_t, CONCRETE.f_c)]))
    assert ref.critical[0] == chk.critical[0]
    assert abs(math.degrees(chk.kink - ref.kink)) < 4.0
    assert chk.kink < 0  # it turns the same way as MTS


def side_notched(method):
    """A strip on a 2 x 2 grid whose notch lies on the side between its two rows."""
    W, H = 0.1, 0.2
    return d.Scene(
        grid=d.Grid(rows=2, cols=2, size=(W / 2, H / 2)), mesh=d.MeshOptions(size=0.01),
        materials={"concrete": CONCRETE}, elements=d.Elements(material="concrete"),
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",)),
                  d.Support(point=(0.0, H), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value={"y": 2e-5}),),
        cracks=(d.Crack(start=(0.0, 0.1), end=(0.02, 0.1)),),
        fracture=d.Fracture(tip_radius=0.005, nucleation=False),
        solver=d.SolverOptions(method=method, check=False))


@pytest.mark.parametrize("method", ["monolithic", "decm-fast", "decm-direct"])
def test_a_crack_along_an_element_side_debonds_its_twin_nodes(method):
    # the notch on the side between the rows: mode I runs it along that side, through the
    # cross point, to the far edge; the twin nodes it passes are split, and the strip comes
    # apart in two (the top edge's reaction falls to nothing). The substructured methods
    # give the pieces a crack cuts off an element coarse nodes of their own
    from decm_fast.mesh.cracks import triangle_pieces

    res = d.solve(side_notched(method))
    (branch,) = res.run.cracks.cracks[0].branches
    path = branch.path()
    assert branch.stopped == "boundary" and path[-1, 0] == pytest.approx(0.1)
    # on the side, not a sliver beside it; within an increment or two of the far edge, where
    # the tip's polygon is half outside the material, it may leave it by under a tip mesh
    # size (decm-fast: 0.26 mm over the last 2.5 mm)
    before = path[:, 0] < 0.1 - 2 * res.run.cracks.increment
    assert np.abs(path[before, 1] - 0.1).max() < 1e-12
    assert np.abs(path[:, 1] - 0.1).max() < res.run.cracks.radius / 10
    gm = res.model.mesh
    n, label = triangle_pieces(gm.triangles, gm.n_nodes)
    assert n == 2
    low = sorted(float(gm.points[label == k, 1].min()) for k in range(2))
    assert low[0] == 0.0 and abs(low[1] - 0.1) < res.run.cracks.radius / 10
    ry = res.reaction_resultants()["top"][1]
    assert abs(ry) < 1e-6 * 3e10 * 1e-4 * 0.1  # of the uncracked strip's E eps W


def test_the_paper_scheme_stops_by_name_on_a_crack_along_a_side():
    # its sweeps over an element whose twin nodes a crack debonds are not built: the run
    # must say so, not run as if nothing were cracked
    with pytest.raises(d.UnsupportedError, match="along a side") as info:
        d.solve(side_notched("decm"))
    assert info.value.history is not None and not isinstance(info.value, d.ConvergenceError)


@pytest.mark.parametrize("material, stop", [("void", "surface"), ("stiff", "material")])
def test_a_tip_ends_on_a_hole_and_stops_at_a_material_that_never_cracks(material, stop):
    # the strip's notch line runs into a round inclusion (R = 8 mm, its contour at x = 67 mm)
    import dataclasses

    scene = strip("hoop", nucleation=False)
    mats = {**scene.materials, "stiff": d.Material(E=3e11, nu=0.2)}  # no f_t: never cracks
    inc = d.Inclusion(shape="circle", center=(0.025, 0.1 - 0.2 / 3), radius=0.008,
                      material=material, elements=[(1, 1)])
    scene = dataclasses.replace(scene, inclusions=(inc,), materials=mats,
                                mesh=d.MeshOptions(size=0.01, inclusion_size=0.002))
    res = d.solve(scene)
    (branch,) = res.run.cracks.cracks[0].branches
    assert branch.stopped == stop
    dist = float(np.hypot(*(branch.tip - np.array([0.075, 0.1])))) - 0.008
    h = res.run.cracks.radius / 10  # the tip mesh size
    if stop == "surface":  # on the hole's (polygonal) contour: a crack mouth
        assert abs(dist) < 0.002 * 0.1
    else:  # short of the contour by about a tip mesh size, not inside the inclusion
        assert 0.2 * h < dist < 2 * h


def test_a_tip_that_meets_a_crack_stops_on_it_and_the_other_crack_carries_on():
    # the notch runs into a crack across its path (x = 60 mm, 20 mm long, along the load):
    # it stops on it, and the crossed crack's lower end carries on to the far side
    import dataclasses

    scene = strip("hoop", nucleation=False)
    scene = dataclasses.replace(scene, cracks=scene.cracks + (
        d.Crack(start=(0.06, 0.09), end=(0.06, 0.11)),))
    res = d.solve(scene)
    notch, across = res.run.cracks.cracks
    (branch,) = notch.branches
    assert branch.stopped == "joined"
    assert branch.tip[0] == pytest.approx(0.06, abs=1e-12)  # on the crossed crack's line
    assert branch.tip[1] == pytest.approx(0.1, abs=1e-4)
    ends = {b.stopped for b in across.branches}
    assert "boundary" in ends
    # the strip is mirror-symmetric about the notch's line (y = 0.1): which end of the
    # crossed crack carries on is a tie that round-off breaks (the lower one on one build of
    # numpy, the upper on another); the one that does starts at its end and reaches x = 0.1
    grown = next(b for b in across.branches if b.stopped == "boundary")
    start = grown.path()[1]
    assert start[0] == pytest.approx(0.06) and abs(start[1] - 0.1) == pytest.approx(0.01)
    assert grown.tip[0] == pytest.approx(0.1)
    # the meeting point is split into its three faces' copies
    gm = res.model.mesh
    at = np.flatnonzero(np.abs(gm.points - branch.tip).max(axis=1) < 1e-9)
    assert len(at) == 3


def test_both_tangency_planes_critical_branch_the_tip():
    # the strip squeezed along its notch to f_c: the field at the tip is uniform uniaxial
    # compression, every vertex of the polygon critical at once and in Leon's tangency
    # regime. Vertices above the notch line take one mirror plane, those below the other:
    # both planes are critical, and the tip branches along both, at +-alpha from the
    # compression axis. The growth after that (closed faces sliding in a field critical
    # everywhere) is not judged here: one increment is made.
    import dataclasses

    from decm_fast.analysis import CrackingAnalysis

    scene = strip("pole", nucleation=False, max_increments=1)
    scene = dataclasses.replace(
        scene, supports=(d.Support(edge="left", fix=("x",)),
                         d.Support(point=(0.0, 0.0), fix=("y",))),
        loads=(d.Load(kind="displacement", edge="right", value={"x": -2e-4}),))
    run = CrackingAnalysis(scene, scene.solver)
    with pytest.raises(d.ConvergenceError) as info:
        run.run()
    assert info.value.reason == "max_increments"
    (crack,) = run.state.cracks.cracks
    first, second = crack.branches
    tip = np.array([0.02, 0.1])
    assert np.abs(first.points[1] - tip).max() < 1e-12 and \
        np.abs(second.points[1] - tip).max() < 1e-12
    angles = sorted(math.degrees(math.atan2(*(b.points[2] - tip)[::-1])) for b in (first, second))
    # Leon's tangency with the uniaxial compression circle at f_c (the strain at step 4 of 8
    # is f_c / E): the crack normal at alpha = atan2(tau*, a/2) / 2 from sigma_1
    f_t, f_c = CONCRETE.f_t, CONCRETE.f_c
    a = leon_a(f_t, f_c)
    C = -f_c / 2
    alpha = 0.5 * math.degrees(math.atan2(math.sqrt(a * (f_t - C - a / 2)), a / 2))
    assert angles == pytest.approx([-alpha, alpha], abs=0.05)
    assert not first.may_fork and not second.may_fork  # once per lineage


def test_a_nucleus_beside_a_crack_starts_its_own_crack_not_one_on_the_faces():
    """A nucleus within one increment of a crack's faces, its direction along that crack
    (the field beside a crack gives it): the crack starts centred on the nucleus, clear of
    the faces. Starting from the nearest face point instead doubled the crack on top of
    itself, a sliver the mesher refined to 130,000 nodes in two elements of a prism."""
    from decm_fast.analysis.cracking import crack_mesh
    from decm_fast.fracture.nucleation import Nucleation, Nucleus
    from decm_fast.fracture.setup import FractureSetup

    scene = strip(notch=0.06, increment=0.005)  # r = 5 mm, so the seeds are r long
    setup = FractureSetup.of(scene)
    cracks = setup.initial_cracks(scene)
    mesh = crack_mesh(scene, cracks)
    assert len(mesh.faces)
    scan = Nucleation(setup)
    point = np.array([0.03, 0.104])  # 4 mm above the notch: clear (r / 2), within r
    assert scan.away(cracks, point[None, :])[0]
    scan.start(mesh.mesh, cracks, Nucleus(-1.0, point, 0.0), 1)
    seed = cracks.cracks[-1].seed
    np.testing.assert_allclose(seed, [[0.0275, 0.104], [0.0325, 0.104]], atol=1e-12)
    assert len(cracks.cracks[-1].branches) == 2  # both ends are tips
    # nor the two face edges next to the tip, which join a copy to the tip's own node: a
    # nucleus by the tip started on one of them and ran back along the notch, on top of it
    # (a doubled crack and, in a law prism, an island 0.5 mm thick that came off)
    scan.start(mesh.mesh, cracks, Nucleus(-1.0, np.array([0.058, 0.1045]), 0.0), 1)
    seed = cracks.cracks[-1].seed
    np.testing.assert_allclose(seed, [[0.0555, 0.1045], [0.0605, 0.1045]], atol=1e-12)
    # the domain's boundary still takes a mouth: a nucleus 2 mm from the left side
    scan.start(mesh.mesh, cracks, Nucleus(-1.0, np.array([0.002, 0.05]), 0.0), 1)
    seed = cracks.cracks[-1].seed
    np.testing.assert_allclose(seed, [[0.0, 0.05], [0.005, 0.05]], atol=1e-12)
    assert len(cracks.cracks[-1].branches) == 1


def test_nucleation_keeps_clear_of_crack_ends_not_of_its_kinks():
    """The clearance (in tip radii) holds around a crack's ends, its tip and its mouth;
    around a kink between two increments only the half tip radius of the line does. Kinks
    every increment, kept clear like ends, had covered a whole cracked prism, whose columns
    then carried 1.4 f_c without cracking again."""
    from decm_fast.fracture.cracks import seed_crack
    from decm_fast.fracture.nucleation import Nucleation
    from decm_fast.fracture.setup import FractureSetup

    scene = strip(notch=0.0, clearance=2.0)  # r = 5 mm: the ends keep 10 mm clear
    setup = FractureSetup.of(scene)
    cracks = setup.initial_cracks(scene)
    crack = cracks.cracks
    crack.append(seed_crack((0.0, 0.1), (0.02, 0.1), "initial", 0, setup.extent, 1e-12))
    crack[-1].branches[0].add(np.array([0.04, 0.11]), 1)  # a kink at (0.02, 0.1), tip beyond
    q = np.array([[0.02, 0.094],  # 6 mm from the kink (and the line): clear
                  [0.04, 0.117],  # 7 mm from the tip: within its clearance
                  [0.0, 0.107],  # 7 mm from the mouth: within its clearance
                  [0.01, 0.102]])  # 2 mm from the line: within r / 2
    np.testing.assert_array_equal(Nucleation(setup).away(cracks, q), [True, False, False, False])


def test_tip_checks_is_the_criterion_of_the_run_before_anything_grows():
    """tip_checks on the initial cracks at the load factor of the run's first increment:
    the run's own check of that tip then, to the bit (the same mesh, field and criterion)."""
    from decm_fast.analysis.cracking import tip_checks

    scene = strip("pole", nucleation=False, max_increments=1)
    with pytest.raises(d.ConvergenceError) as info:
        d.solve(scene)
    first = info.value.history.increments[0]
    (tip,) = tip_checks(scene, scene.steps.load_factors[first.step - 1])
    assert (tip.crack, tip.index) == (first.crack, first.branch)
    np.testing.assert_array_equal(tip.branch.tip, [0.02, 0.1])
    assert tip.check.d == first.d < 0 and tip.check.direction == first.direction
    assert tip.check.kink == first.kink


def test_a_mesh_that_runs_away_mid_run_raises_with_the_crack_history(monkeypatch):
    """A remesh that fails (here the fourth mesh of the run is made to) ends the run with
    a MeshError naming the step and carrying the increments made until then."""
    import decm_fast.analysis.cracking as cracking

    plain, calls = cracking.build_mesh, []

    def failing(*args, **kw):
        calls.append(1)
        if len(calls) == 4:
            raise d.MeshError("an element mesh ran away (forced)")
        return plain(*args, **kw)

    monkeypatch.setattr(cracking, "build_mesh", failing)
    with pytest.raises(d.MeshError, match=r"step \d+, after 2 crack increments: an element "
                                          r"mesh ran away \(forced\)") as info:
        d.solve(strip("pole", nucleation=False))
    assert len(info.value.history.increments) == 2
    assert info.value.history.failure_report()[0] == "  last increments:"
