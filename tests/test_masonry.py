"""Masonry joints: a Mohr-Coulomb cohesive interface (cohesion + friction x compression, a
tension cut-off), Coulomb contact once broken; and a brick course sliding on its bed."""

from pathlib import Path

import numpy as np
import pytest
from conftest import contact_laws_hold

import decm_fast as d
from decm_fast.contact import BONDED, laws

SCENES = Path(__file__).parent.parent / "scenes"
W, P, MU = 0.05, 1.0e4, 0.3  # the friction blocks: width, pressure, friction


def test_a_mohr_coulomb_pair_breaks_at_cohesion_plus_friction_times_compression():
    class Pairs:
        length, friction = np.ones(2), np.full(2, 0.5)
        tensile, shear = np.full(2, 1e3), np.full(2, 2e3)  # Pa; the second a constant shear
        mohr_coulomb = np.array([True, False])

    state = np.full(2, BONDED)
    N = np.array([4e3, 4e3])  # N of compression on 1 m^2: the first holds 2e3 + 0.5 x 4e3
    assert laws.next_debonding(state, N, np.array([3.99e3, 1.99e3]), Pairs, 1.0) is None
    p, ratio = laws.next_debonding(state, N, np.array([4.01e3, 1.99e3]), Pairs, 1.0)
    assert p == 0 and ratio == pytest.approx(4.01e3 / 4e3)
    p, _ = laws.next_debonding(state, N, np.array([3.99e3, 2.01e3]), Pairs, 1.0)
    assert p == 1  # a constant shear strength does not grow with the compression
    # the tension cut-off
    p, ratio = laws.next_debonding(state, np.array([-1.5e3, 0.0]), np.zeros(2), Pairs, 1.0)
    assert p == 0 and ratio == pytest.approx(1.5)


def bed_joint(cohesion, settle, count=30):
    """The friction blocks' block on its bed, joined by a Mohr-Coulomb joint, under the
    pressure P and a horizontal displacement of its top."""
    sc = d.load_scene(SCENES / "contact_friction_blocks.toml")
    joint = d.Interface(kind="cohesive", between="rows", friction=MU, cohesion=cohesion,
                        tensile_strength=1e4)
    return d.Scene(**{**sc.__dict__, "interfaces": (joint,), "steps": d.Steps(count)}
                   ).with_solver(method="monolithic", contact=settle, check=False)


@pytest.mark.parametrize("settle", ["align", "newton"])
def test_a_bed_joint_with_cohesion_peaks_above_friction_then_slides_at_mu_p_w(settle):
    """The joint debonds pair by pair from its loaded corner, so the peak lies between the
    friction plateau and (cohesion + mu P) W; a larger cohesion peaks higher; once every
    pair is broken the block slides on Coulomb contact at mu P W exactly."""
    peaks = []
    for c in (2e3, 5e3):
        res = d.solve(bed_joint(c, settle))
        contact_laws_hold(res)
        R = np.array([-row["reactions"]["bottom"][0] for row in res.step_table()])
        last = res.step_table()[-1]["counts"]
        assert last["bonded"] == 0 and last["debonded"] == len(res.contact.pairs)
        assert MU * P * W < R.max() < (c + MU * P) * W
        assert np.abs(R[-10:] / (MU * P * W) - 1).max() < 1e-8
        peaks.append(R.max())
    # measured: 151.7 N and 160.6 N (a 10% margin held only while Pairs.length gave some
    # pairs another pair's tributary length)
    assert peaks[1] > peaks[0] * 1.03


def test_each_pair_carries_its_own_tributary_length():
    """Pairs.length: half of each side segment at its two ends, so along every relaxed side
    the lengths sum to the side's length and match the pairs' own positions."""
    from decm_fast.mesh import build_mesh
    from decm_fast.mesh.twins import split_twins
    scene = bed_joint(2e3, "align")
    gm, pairs = split_twins(build_mesh(scene), scene)
    for side in set(pairs.sides):
        on = np.array([s == side for s in pairs.sides])
        axis = 1 - int(pairs.axis[on][0])  # the coordinate along the side
        s = pairs.points[on, axis]
        order = np.argsort(s)
        s, L = s[order], pairs.length[on][order]
        want = np.zeros(len(s))
        want[:-1] += 0.5 * np.diff(s)
        want[1:] += 0.5 * np.diff(s)
        assert np.allclose(L, want, rtol=1e-12, atol=0), (side, L, want)


def test_align_and_newton_break_the_joint_alike():
    a = d.solve(bed_joint(2e3, "align"))
    b = d.solve(bed_joint(2e3, "newton"))
    Ra = np.array([-row["reactions"]["bottom"][0] for row in a.step_table()])
    Rb = np.array([-row["reactions"]["bottom"][0] for row in b.step_table()])
    assert Ra.max() == pytest.approx(Rb.max(), rel=1e-6)  # the same first breaks
    assert np.abs(Ra - Rb).max() <= 0.1 * Ra.max()  # the path of the cascade may differ


@pytest.mark.parametrize("settle", ["align", "newton"])
def test_a_brick_course_slides_on_its_bed_at_mu_n(settle):
    """A course of four bricks with dry head joints on a clamped bed, pre-compressed and
    pushed along by its top: it slides at H = mu N (the issue asks 0.5%; it is exact)."""
    sc = d.load_scene(SCENES / "contact_friction_blocks.toml")
    course = d.Scene(**{**sc.__dict__, "grid": d.Grid(rows=2, cols=4, size=(W, W)),
                        "interfaces": (d.Interface(kind="contact", between="all",
                                                   friction=MU),)}).with_solver(
        method="monolithic", contact=settle, check=False)
    res = d.solve(course)
    contact_laws_hold(res)
    R = np.array([-row["reactions"]["bottom"][0] for row in res.step_table()])
    N = P * 4 * W
    assert np.abs(R[-5:] / (MU * N) - 1).max() < 1e-6


def rocking_block(H, settle, b=0.05, h=0.25, p=1e4):
    """A block b wide and h tall on a clamped bed, a dry joint between (friction 0.6, far
    above the H / N = b / (2 h) = 0.1 of rocking), N = p b and H on its top edge."""
    return d.Scene(grid=d.Grid(rows=2, cols=1, widths=[b], heights=[h, 0.05]),
                   mesh=d.MeshOptions(size=0.005),
                   materials={"block": d.Material(E=2e10, nu=0.2)},
                   elements=d.Elements(material="block"),
                   interfaces=(d.Interface(kind="contact", between="rows", friction=0.6),),
                   supports=(d.Support(edge="bottom", fix=("x", "y")),),
                   loads=(d.Load(kind="traction", edge="top", value=(H / b, -p)),),
                   solver=d.SolverOptions(method="monolithic", check=False, contact=settle),
                   name="rocking_block")


@pytest.mark.parametrize("settle", ["align", "newton"])
def test_a_slender_block_rocks_at_n_b_over_2_h(settle):
    """Under load control the block holds while the resultant stays on its joint and comes
    off as unrestrained once it leaves it: the largest H held, found by bisection, is the
    rigid limit N b / (2 h) (the issue asks 5%; small strains know no P-delta, so the
    stiffness does not enter)."""
    b, h, p = 0.05, 0.25, 1e4
    limit = p * b * b / (2 * h)

    def holds(H):
        try:
            d.solve(rocking_block(H, settle))
            return True
        except d.ConvergenceError as err:
            assert err.reason == "unrestrained"
            return False

    lo, hi = 0.8 * limit, 1.2 * limit
    assert holds(lo) and not holds(hi)
    while hi - lo > 0.005 * limit:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    assert 0.99 * limit <= lo and hi <= 1.01 * limit


def test_the_running_bond_helper_lays_the_bricks():
    """The shear wall workload (bench/scenes): half-brick elements of 110 x 62 mm, 18
    courses between two beams; every bed joint relaxed, head joints alternating course by
    course, the inside of each brick bonded; the TOML file and the Python helper give the
    same scene."""
    scene = d.load_scene(Path(__file__).parent.parent / "bench" / "scenes"
                         / "masonry_shear_wall.toml")
    g = scene.grid
    assert (g.rows, g.cols) == (20, 9)
    assert np.allclose(g.widths, 0.11) and np.allclose(g.heights[1:-1], 0.062)
    assert g.heights[0] == g.heights[-1] == 0.1
    relaxed = scene.relaxed_sides()
    bottom_course = 18  # grid rows count from the top: the beam is row 19
    vertical = {c for (ra, ca), (rb, cb) in relaxed if ra == rb == bottom_course for c in [ca]}
    assert vertical == {1, 3, 5, 7}  # whole bricks from the left end
    vertical = {ca for (ra, ca), (rb, cb) in relaxed if ra == rb == bottom_course - 1}
    assert vertical == {0, 2, 4, 6}  # a half brick first
    beds = {ra for (ra, _), (rb, _) in relaxed if rb == ra + 1}
    assert beds == set(range(19))  # every course's bed, the beams' included
    assert not any(ra == rb == r for (ra, _), (rb, _) in relaxed for r in (0, 19))
    wall = d.Masonry(brick=(0.21, 0.052), joint=0.01, courses=18, length=4.5, beam=0.1,
                     beam_material="steel", kind="cohesive", friction=0.75, cohesion=0.35e6,
                     tensile_strength=0.25e6)
    again = wall.scene(**{k: v for k, v in scene.__dict__.items()
                          if k not in ("grid", "elements", "interfaces")},
                       elements=d.Elements(material="brick"))
    assert again == scene


def small_wall(settle):
    """Three courses, two bricks long, on a clamped beam: pre-compressed, then sheared by
    its top."""
    wall = d.Masonry(brick=(0.21, 0.052), joint=0.01, courses=3, length=2.0, beam=0.1,
                     beam_material="steel", kind="cohesive", friction=0.75, cohesion=0.1e6,
                     tensile_strength=0.05e6)
    return wall.scene(
        mesh=d.MeshOptions(size=0.03), analysis=d.Analysis(thickness=0.1),
        materials={"brick": d.Material(E=1.67e10, nu=0.15), "steel": d.Material(E=2e11, nu=0.3)},
        elements=d.Elements(material="brick"),
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="traction", edge="top", value=(0.0, -0.3e6), constant=True),
               d.Load(kind="displacement", edge="top", value={"x": 2e-4})),
        steps=d.Steps(8),
        solver=d.SolverOptions(method="monolithic", check=False, contact=settle,
                               max_cycles=20000))


def test_a_small_running_bond_wall_meets_every_joint_law():
    """The joints break and the wall slides on a bed joint: every law holds at every step,
    the base carries the pre-compression and what the top is pushed with, at most
    (c + mu sigma) times the bed joint and at the end mu N."""
    res = d.solve(small_wall("newton"))
    contact_laws_hold(res)
    last = res.step_table()[-1]
    assert last["counts"]["debonded"] > 0
    N = 0.3e6 * 0.1 * 0.44  # the pre-compression on the 440 mm top
    bottom = np.array([row["reactions"]["bottom"] for row in res.step_table()])
    top = np.array([row["reactions"]["top"] for row in res.step_table()])
    assert np.allclose(bottom[:, 1], N, rtol=1e-9)
    assert np.abs(bottom[:, 0] + top[:, 0]).max() <= 1e-9 * N
    # pushed far enough, it slides on a bed joint at mu N; before, the bed joint's cohesion
    # carries a little more (measured 9,976 N against mu N = 9,900 N), never more than
    # (cohesion + mu sigma) times the bed joint
    assert np.abs(bottom[:, 0]).max() <= (0.1e6 * 0.44 * 0.1 + 0.75 * N) * (1 + 1e-8)
    assert abs(bottom[-1, 0]) == pytest.approx(0.75 * N, rel=1e-8)


def test_on_the_small_wall_align_fails_by_name_where_newton_holds():
    """The one-at-a-time settle takes another path through the same wall than Newton's,
    which keeps everything held: at step 5 a pair of the bed joint at y = 0.1 keeps
    changing state and back (chattering), and the settle stops naming it. Brittle joints
    and steps this large make such paths (the static problem may have no answer there);
    smaller steps or softening joints are what would avoid them. (While Pairs.length gave
    some pairs another pair's tributary length, this path ended at step 6 on a loose half
    brick, Unrestrained at [0.0, 0.224].)"""
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(small_wall("align"))
    assert err.value.reason == "chattering" and "at [0.275, 0.1]" in str(err.value)
    assert "step 5" in str(err.value)


def test_the_shear_wall_begins_as_pinned():
    """The bench's running-bond shear wall (``bench/scenes/masonry_shear_wall.toml``: its
    whole run to 4 mm takes 40 s, so it is a bench workload) through its first two steps,
    to 0.04 mm: elastic at the first, 14 joint pairs broken at the second. The top beam is
    a platen: the base carries its 29.7 kN at every step, and the top stays level."""
    scene = d.load_scene(Path(__file__).parent.parent / "bench" / "scenes"
                         / "masonry_shear_wall.toml")
    f = scene.steps.factors[:2]
    loads = tuple(d.Load(kind="displacement", edge="top", value={"x": ld.value[0] * f[-1]})
                  if ld.kind == "displacement" else ld for ld in scene.loads)
    res = d.solve(d.Scene(**{**scene.__dict__, "loads": loads,
                             "steps": d.Steps(factors=tuple(v / f[-1] for v in f))}))
    contact_laws_hold(res)
    rows = res.step_table()
    assert [r["driven"] for r in rows] == pytest.approx([2e-5, 4e-5], rel=1e-12)
    # measured on this code: a change is a regression unless explained (13,259 N with 31
    # pairs broken while Pairs.length gave some pairs another pair's tributary length)
    assert [-r["reactions"]["bottom"][0] for r in rows] == pytest.approx(
        [7345.186277582601, 13459.678021544765], rel=1e-6)
    assert rows[0]["counts"]["bonded"] == len(res.contact.pairs)
    assert rows[1]["counts"] == {"bonded": 1049, "stick": 0, "slip": 0, "open": 14,
                                 "debonded": 14}
    for r in rows:
        assert r["reactions"]["bottom"][1] == pytest.approx(29.7e3, rel=1e-9)
    top = res.model.mesh.edge_nodes["top"]
    uy = res.displacement.reshape(-1, 2)[top, 1]
    assert np.ptp(uy) <= 1e-12 * np.abs(res.displacement).max()


def test_a_brick_with_its_potential_crack_splits_in_tension_and_dissipates_G_F():
    """``brick_crack`` (Lourenco & Rots' potential vertical crack in the middle of each
    brick): one brick pulled apart along its length carries at most f_t times its section,
    then softens to nothing, and the work done equals G_F times the crack's area (the bulk
    gives back its elastic energy). Measured: 11,766 N at the last elastic step against
    12,400 N (the yield falls between steps), 0.4942 J against 0.496 J."""
    wall = d.Masonry(brick=(0.21, 0.052), joint=0.01, courses=1, length=1.0, kind="cohesive",
                     friction=0.75, tensile_strength=0.25e6, cohesion=0.35e6, G_F=18.0,
                     G_F_II=125.0, brick_crack=d.BrickCrack(tensile_strength=2.0e6, G_F=80.0))
    (crack,) = wall.interfaces()  # one course, one brick: no bed or head joint
    assert crack.sides == (((0, 0), (0, 1)),) and crack.G_F == 80.0
    scene = wall.scene(
        mesh=d.MeshOptions(size=0.02), analysis=d.Analysis(thickness=0.1),
        materials={"brick": d.Material(E=1.67e10, nu=0.15)},
        elements=d.Elements(material="brick"),
        supports=(d.Support(edge="left", fix=("x",)), d.Support(point=(0.0, 0.0), fix=("y",))),
        loads=(d.Load(kind="displacement", edge="right", value={"x": 3e-4}),),
        steps=d.Steps(60),
        solver=d.SolverOptions(method="monolithic", check=False, contact="newton"))
    curve = d.solve(scene).load_curve()
    F, u = np.asarray(curve.load), np.asarray(curve.displacement)
    area = 0.062 * 0.1
    assert 0.9 * 2.0e6 * area <= F.max() <= 2.0e6 * area * (1 + 1e-9)
    assert abs(F[-1]) <= 1e-3 * F.max()
    work = np.trapezoid(np.r_[0.0, F], np.r_[0.0, u])
    assert work == pytest.approx(80.0 * area, rel=0.01)
