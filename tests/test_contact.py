"""Contact at the twin nodes: friction, Mode I/II detection, debonding, outputs, errors."""

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import rel_max

import decm_fast as d
from decm_fast import contact
from decm_fast.contact import laws, problem, settle

SCENES = Path(__file__).parent.parent / "scenes"
W, P, MU = 0.05, 1.0e4, 0.3


def friction_scene(**kw):
    return d.load_scene(SCENES / "contact_friction_blocks.toml").with_solver(**kw)


@pytest.fixture(scope="module")
def friction():
    return d.solve(friction_scene(), check=False)


def test_friction_plateau_at_mu_p_width(friction):
    limit = MU * P * W
    R = np.array([-row["reactions"]["bottom"][0] for row in friction.step_table()])
    top = np.array([row["reactions"]["top"][0] for row in friction.step_table()])
    assert np.allclose(R, top, rtol=1e-8)  # the driven edge and the support balance
    assert R[0] < R[1] < R[2]  # it rises while the block is held
    plateau = R[-8:]
    assert np.abs(plateau / limit - 1).max() < 0.01
    assert R.max() <= limit * (1 + 1e-6)  # never more than Coulomb allows


def test_pairs_stick_below_the_friction_limit(friction):
    limit = MU * P * W
    rows = friction.step_table()
    low = [r for r in rows if -r["reactions"]["bottom"][0] < 0.4 * limit]
    assert low, "the first steps must stay well below the limit"
    for r in low:
        assert r["counts"]["stick"] == 11 and r["counts"]["slip"] == r["counts"]["open"] == 0
    assert rows[-1]["counts"]["slip"] > 0 and rows[-1]["counts"]["stick"] == 0


@pytest.mark.parametrize("method", ["monolithic", "decm", "decm-direct"])
def test_friction_same_with_every_method(friction, method):
    other = d.solve(friction_scene(method=method), check=False)
    assert rel_max(other.displacement, friction.displacement) < 1e-6
    assert [r["counts"] for r in other.step_table()] == \
        [r["counts"] for r in friction.step_table()]


@pytest.fixture(scope="module")
def eccentric():
    return d.solve(d.load_scene(SCENES / "contact_eccentric_block.toml"), check=False)


def test_eccentric_load_opens_one_side(eccentric):
    t = eccentric.pair_table()
    open_ = np.array([s == "open" for s in t["state"]])
    assert open_.any() and (~open_).any()
    # closed under the load (x = 5 mm), open beyond: one contiguous Mode I zone
    assert t["x"][~open_].max() < t["x"][open_].min()
    assert t["x"][~open_].min() == 0.0 and t["x"][open_].max() == pytest.approx(W)
    # the closed pairs carry the whole load
    assert t["normal_force"][~open_].sum() == pytest.approx(-400.0, rel=1e-9)


def test_no_compenetration_and_complementarity(eccentric):
    tol = eccentric.scene.solver.tol
    t = eccentric.pair_table()
    gap, N, T = t["gap"], t["normal_force"], t["tangential_force"]
    u, F = eccentric.umax, np.abs(N).max()
    assert gap.min() >= -tol * u  # no compenetration beyond tol
    assert N.max() <= tol * F  # compression only
    assert np.abs(gap * N).max() <= tol * u * F  # gap * force ~ 0, pair by pair
    assert (np.abs(T) - 0.5 * np.abs(N)).max() <= tol * F  # |t| <= mu |n|
    q = eccentric.contact_quality()
    assert q["max_compenetration_relative"] <= tol and q["max_force_on_open_pairs"] == 0.0


def test_eccentric_same_with_decm_fast(eccentric):
    fast = d.solve(d.load_scene(SCENES / "contact_eccentric_block.toml"), method="decm-fast",
                   check=False)
    assert fast.pair_table()["state"] == eccentric.pair_table()["state"]
    assert rel_max(fast.displacement, eccentric.displacement) < 1e-6


@pytest.fixture(scope="module")
def tiles():
    return d.solve(d.load_scene(SCENES / "cohesive_tiles_thermal.toml"), check=False)


def test_tiles_debond_from_the_joints(tiles):
    pairs = tiles.contact.pairs
    joints = np.array([0.10, 0.11, 0.21, 0.22])  # edges of the two 10 mm joints
    debonds = [(c.step, c.iteration, c.pair) for c in tiles.history.changes
               if c.old == contact.BONDED]
    assert debonds, "the heating must debond some pairs"
    first_step = debonds[0][0]
    first = [p for s, _, p in debonds if s == first_step]
    x = pairs.points[first, 0]
    # the very first pairs to go sit at a joint edge; the whole first wave near the joints
    assert np.abs(pairs.points[debonds[0][2], 0] - joints).min() < 1e-9
    assert np.abs(x[:, None] - joints[None]).min(1).max() < 0.035
    # the middles of the tiles are still bonded then
    rec = tiles.steps[first_step - 1].contact
    centre = np.abs(pairs.points[:, 0][:, None] - np.array([0.05, 0.16, 0.27])[None]).min(1)
    assert (rec.state[centre < 0.01] == contact.BONDED).all()
    assert not rec.debonded[centre < 0.01].any()
    # and the debonding spreads, irreversibly, over the steps
    n = [r["counts"]["debonded"] for r in tiles.step_table()]
    assert n == sorted(n) and 0 < n[-1] < len(pairs)


def test_tiles_reaction_balance(tiles):
    # a uniform temperature change loads nothing from outside: the reactions sum to zero
    for row in tiles.step_table():
        R = np.sum(list(row["reactions"].values()), axis=0)
        scale = max(np.abs(tiles.pair_table()["normal_force"]).max(), 1.0)
        assert np.abs(R).max() <= 1e-8 * scale


@pytest.fixture(scope="module")
def wall():
    return d.solve(d.load_scene(SCENES / "contact_masonry_wall.toml"), check=False)


def test_wall_cross_points_have_four_copies(wall):
    gm = wall.model.mesh
    copies = np.bincount(gm.copy_of)
    inner_cross = [(0.05, 0.05), (0.05, 0.1), (0.1, 0.05), (0.1, 0.1)]
    for xy in inner_cross:
        n = np.flatnonzero(np.all(np.isclose(gm.points, xy), axis=1))
        assert len(n) == 4 and copies[gm.copy_of[n[0]]] == 4


def test_wall_contact_laws_hold_at_every_step(wall):
    tol = wall.scene.solver.tol
    for k, row in enumerate(wall.step_table()):
        q = wall.contact_quality(k)
        assert q["max_compenetration_relative"] <= tol
        assert q["max_tension_in_contact"] == 0.0 and q["max_force_on_open_pairs"] == 0.0
        assert q["max_coulomb_excess_relative"] <= 10 * tol
        # the base carries the 300 N lateral load (2 kPa on 0.15 m) and the 3 kN on top
        R = row["reactions"]["bottom"]
        assert R[0] == pytest.approx(-2.0e3 * 0.15 * row["factor"], rel=1e-6)
        assert R[1] == pytest.approx(2.0e4 * 0.15, rel=1e-6)
    last = wall.step_table()[-1]["counts"]
    assert last["slip"] > 0 and last["open"] > 0 and last["stick"] > 0
    # the pairs at the clamped base are held by the support: they carry nothing, never slip
    t = wall.pair_table()
    base = t["y"] == 0.0
    assert base.sum() == 2 and all(s == "stick" for s in np.array(t["state"])[base])
    assert not t["normal_force"][base].any() and not t["tangential_force"][base].any()


def test_wall_same_with_monolithic(wall):
    ref = d.solve(d.load_scene(SCENES / "contact_masonry_wall.toml"), method="monolithic",
                  check=False)
    assert ref.pair_table()["state"] == wall.pair_table()["state"]
    assert rel_max(ref.displacement, wall.displacement) < 1e-6


@pytest.mark.parametrize("path", ["dense", "sparse"])
def test_wall_same_through_the_refactorized_pair_system(wall, monkeypatch, path):
    # by default released ties are solved against one all-tied factorization; here the
    # reduced system is assembled and factorized anew for each tie pattern instead, dense or
    # sparse (as when a state releases more than BORDER_MAX components)
    assert wall.contact.reduced_factorizations == 1
    assert wall.contact.bordered_iterations == sum(r["iterations"]
                                                      for r in wall.step_table())
    monkeypatch.setattr(problem, "BORDER_MAX", 0)
    if path == "sparse":
        monkeypatch.setattr(problem, "DENSE_LIMIT", 0)
    calls = []
    factorize = problem.factorize_any  # counts the sparse factorizations only
    monkeypatch.setattr(problem, "factorize_any",
                        lambda A: (sp.issparse(A) and calls.append(A.shape)) or factorize(A))
    res = d.solve(d.load_scene(SCENES / "contact_masonry_wall.toml"), check=False)
    iterations = sum(r["iterations"] for r in res.step_table())
    assert res.contact.bordered_iterations == 0
    # one factorization per tie pattern met, fewer than the iterations
    assert 1 < res.contact.reduced_factorizations < iterations
    assert (len(calls) == res.contact.reduced_factorizations) == (path == "sparse")
    assert res.pair_table()["state"] == wall.pair_table()["state"]
    assert rel_max(res.displacement, wall.displacement) < 1e-9


def test_cholesky_delete_matches_a_fresh_factorization():
    from decm_fast.kernels import cholesky_delete

    rng = np.random.default_rng(3)
    for k in (1, 2, 7, 40):
        A = rng.standard_normal((k, k))
        W = A @ A.T + k * np.eye(k)
        for j in range(k):
            L = np.zeros((48, 48))
            L[:k, :k] = np.linalg.cholesky(W)
            cholesky_delete(L, k, j)
            keep = np.delete(np.arange(k), j)
            ref = np.linalg.cholesky(W[np.ix_(keep, keep)])
            assert np.abs(L[:k - 1, :k - 1] - ref).max(initial=0.0) < 1e-12 * k
            assert not L[k - 1:].any() and not L[:, k - 1:].any()


@pytest.mark.parametrize("method", ["monolithic", "decm-fast"])
def test_bonded_scene_through_the_contact_path(method):
    # a cohesive interface that never breaks is bonded: it must give the merged answer
    base = d.load_scene(SCENES / "paper_3x3.toml")
    tied = d.Scene(**{**base.__dict__, "interfaces": (
        d.Interface(kind="cohesive", between="all", friction=0.3),)})
    ref = d.solve(base, method="monolithic")
    res = d.solve(tied, method=method, tol=1e-12, check=False)
    assert res.contact is not None and len(res.contact.pairs) > 0
    # merged node n and each of its copies carry the same displacement
    u = res.displacement[np.arange(len(res.points))]
    merged = res.model.mesh.copy_of
    assert np.abs(u - ref.displacement[merged]).max() <= 1e-10 * np.abs(ref.displacement).max()


def test_non_convergence_raises_with_the_pair_history():
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(friction_scene(method="monolithic", max_cycles=3), check=False)
    e = err.value
    assert e.reason == "max_cycles"
    assert e.history.changes and e.history.pair_history(e.history.changes[-1].pair)


def test_chattering_raises(monkeypatch):
    monkeypatch.setattr(settle, "MAX_CHANGES", 0)
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(friction_scene(method="monolithic"), check=False)
    assert err.value.reason == "chattering" and "changed state" in str(err.value)


def test_a_pair_flipping_back_and_forth_is_chattering(monkeypatch):
    # a pair that opens and closes again and again, nothing else changing, is caught after
    # MAX_FLIPS returns, long before MAX_CHANGES
    def flip(state, *args, **kw):
        return (3, contact.OPEN if state[3] != contact.OPEN else contact.STICK, 1.0), 1.0, None

    monkeypatch.setattr(laws, "next_change", flip)
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(friction_scene(method="monolithic"), check=False)
    assert err.value.reason == "chattering"
    history = err.value.history.pair_history(3)
    assert len(history) == settle.MAX_FLIPS + 2 < settle.MAX_CHANGES
    assert [c.new for c in history[:2]] == [contact.OPEN, contact.STICK]


def test_frictionless_sliding_block_is_unrestrained():
    sc = d.load_scene(SCENES / "contact_friction_blocks.toml")
    sc = d.Scene(**{**sc.__dict__, "interfaces": (
        d.Interface(kind="contact", between="rows", friction=0.0),),
        "loads": (d.Load(kind="traction", edge="top", value=(0.0, -1e4)),
                  d.Load(kind="traction", edge="left", value=(1e3, 0.0)))})
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(sc, method="monolithic", check=False)
    assert err.value.reason == "unrestrained"


@pytest.mark.parametrize("kw,key", [
    ({"kind": "contact", "sides": (((0, 0), (0, 5)),)}, "sides"),
    ({"kind": "contact", "sides": (((0, 0), (1, 1)),)}, "sides"),
    ({"kind": "contact", "between": "rows", "friction": -0.1}, "friction"),
    ({"kind": "contact", "between": "rows", "tensile_strength": 1e5}, "tensile_strength"),
    ({"kind": "bonded", "between": "rows", "shear_strength": 1e5}, "shear_strength"),
    ({"kind": "glued", "between": "rows"}, "kind"),
    ({"kind": "contact", "between": "rows", "cols": (0,)}, "cols"),
])
def test_bad_interface_is_refused(kw, key):
    base = d.load_scene(SCENES / "paper_3x3.toml")
    with pytest.raises(d.SceneError) as err:
        d.Scene(**{**base.__dict__, "interfaces": (d.Interface(**kw),)})
    assert key in str(err.value)


def test_cli_writes_the_contact_outputs(tmp_path):
    from decm_fast.cli import main

    out = tmp_path / "o"
    assert main(["run", str(SCENES / "contact_eccentric_block.toml"), "--out", str(out),
                 "--quiet"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"steps.csv", "pairs.csv", "steps.pvd", "load_displacement.png", "deformed.png",
            "result.vtu", "step_0001.vtu", "step_0004.vtu"} <= names
    s = json.loads((out / "summary.json").read_text())
    assert len(s["steps"]) == 4 and s["steps"][-1]["counts"]["open"] > 0
    assert s["contact"]["max_compenetration"] == 0.0
    lines = (out / "steps.csv").read_text().splitlines()
    assert lines[0].startswith("step,factor,imposed_displacement") and len(lines) == 5
    pairs = (out / "pairs.csv").read_text().splitlines()
    assert len(pairs) == 14 and "open" in pairs[-1]


def test_a_change_that_frees_a_piece_is_held_back_and_the_step_settles(monkeypatch):
    """The block held by contact alone: its closed pairs are opened one by one, lowest
    first, until an opening would leave it free. That change is undone and held back
    instead of ending the step as unrestrained, the contact laws then close the others
    again, and the step ends where the plain settle does."""
    scene = d.load_scene(SCENES / "contact_eccentric_block.toml").with_solver(
        method="monolithic")
    plain = d.solve(scene, check=False)
    real = laws.next_change
    forcing = {"on": True}

    def opening_first(state, *args, refused=None, **kw):
        if forcing["on"] and (refused is None or not refused.any()):
            closed = np.flatnonzero(state != contact.OPEN)
            if len(closed):
                return (int(closed[0]), contact.OPEN, 1.0), 1.0, None
        forcing["on"] = False  # once one change was refused, the laws alone
        return real(state, *args, refused=refused, **kw)

    monkeypatch.setattr(laws, "next_change", opening_first)
    res = d.solve(scene, check=False)
    refused = res.run.history.refused
    assert len(refused) == 1 and refused[0].new == contact.OPEN and refused[0].step == 1
    assert len(res.run.history.changes) > len(plain.run.history.changes)
    # the pairs opened and closed again stick from where they closed (friction remembers
    # the path), so the fields agree to the slip that made: 3.5e-4 of the largest
    # displacement, where a settle that had ended unrestrained gives nothing
    u, u0 = res.steps[-1].u, plain.steps[-1].u
    assert np.abs(u - u0).max() <= 1e-3 * np.abs(u0).max()
    np.testing.assert_array_equal(res.pair_table()["state"], plain.pair_table()["state"])


@pytest.mark.parametrize("name", ["contact_friction_blocks", "contact_eccentric_block",
                                  "contact_masonry_wall", "cohesive_tiles_thermal"])
def test_the_active_set_settle_ends_where_every_law_holds(name):
    """``contact = "active-set"`` changes every violating pair at once. Its last step meets
    every contact law to tol as the pair-at-a-time settle's does. Without friction in play
    the answer is the same (the eccentric block, the tiles); the blocks' plateau is mu p W.
    The wall, a path-dependent frictional problem, ends in another admissible state (one
    pair at the friction limit more slipping), in 58 iterations instead of 345."""
    scene = d.load_scene(SCENES / f"{name}.toml").with_solver(method="monolithic")
    align = d.solve(scene, check=False)
    fast = d.solve(scene.with_solver(contact="active-set"), check=False)
    for s in range(len(fast.steps)):
        q = fast.contact_quality(s)
        assert q["max_compenetration_relative"] <= 1e-8
        assert q["max_tension_in_contact"] == 0.0 and q["max_force_on_open_pairs"] == 0.0
        assert q["max_coulomb_excess_relative"] <= 1.01e-8
    its = [sum(s["iterations"] for s in r.step_table()) for r in (align, fast)]
    u, u0 = fast.steps[-1].u, align.steps[-1].u
    if name in ("contact_eccentric_block", "cohesive_tiles_thermal"):
        assert np.abs(u - u0).max() <= 1e-10 * np.abs(u0).max()
    if name == "contact_friction_blocks":
        R = np.array([-row["reactions"]["bottom"][0] for row in fast.step_table()])
        assert np.abs(R[-8:] / (MU * P * W) - 1).max() < 0.01
    if name in ("contact_friction_blocks", "contact_masonry_wall"):
        assert its[1] < its[0] / 2  # far fewer iterations where many pairs change
    if name == "contact_masonry_wall":
        assert np.abs(u - u0).max() <= 0.02 * np.abs(u0).max()


def test_the_active_set_settle_goes_on_one_pair_at_a_time_where_its_changes_free_a_piece(
        monkeypatch):
    """The block held by contact alone, every pair made to look in tension once: the
    active set opens them all at once, which leaves the block free. The settle then goes on
    one change at a time from the last states that held, and ends where it does unforced."""
    scene = d.load_scene(SCENES / "contact_eccentric_block.toml").with_solver(
        method="monolithic", contact="active-set")
    plain = d.solve(scene, check=False)
    real_solve, real_step = problem.PairProblem.solve, settle.settle_step
    once = {"left": 1}

    def pulled(self, state, *args):
        sol = real_solve(self, state, *args)
        if sol is not None and once["left"] and (state != contact.OPEN).all():
            once["left"] = 0
            sol.lam_n[:] = -np.abs(sol.lam_n).max()  # every pair in tension
        return sol

    fell = []
    monkeypatch.setattr(problem.PairProblem, "solve", pulled)
    monkeypatch.setattr(settle, "settle_step", lambda *a: fell.append(a[2]) or real_step(*a))
    res = d.solve(scene, check=False)
    assert fell == [1] and once["left"] == 0
    u, u0 = res.steps[-1].u, plain.steps[-1].u
    assert np.abs(u - u0).max() <= 1e-10 * np.abs(u0).max()


def test_the_active_set_settle_hands_diverging_slipping_forces_to_one_change_at_a_time(
        monkeypatch):
    """Slipping forces beyond DIVERGING times the largest reaction of the pairs held are
    taken as a diverging fixed point (on a cracked prism they fed each other to 1e304 N);
    the settle goes on one change at a time from the last states within the bound. Made to
    trigger at the first slipping force here, the friction blocks still end on every law,
    their plateau mu p W."""
    scene = d.load_scene(SCENES / "contact_friction_blocks.toml").with_solver(
        method="monolithic", contact="active-set")
    real_step = settle.settle_step
    fell = []
    monkeypatch.setattr(settle, "DIVERGING", 1e-30)
    monkeypatch.setattr(settle, "settle_step", lambda *a: fell.append(a[2]) or real_step(*a))
    res = d.solve(scene, check=False)
    assert fell  # handed over
    for s in range(len(res.steps)):
        q = res.contact_quality(s)
        assert q["max_compenetration_relative"] <= 1e-8
        assert q["max_tension_in_contact"] == 0.0 and q["max_force_on_open_pairs"] == 0.0
        assert q["max_coulomb_excess_relative"] <= 1.01e-8
    R = np.array([-row["reactions"]["bottom"][0] for row in res.step_table()])
    assert np.abs(R[-8:] / (MU * P * W) - 1).max() < 0.01


def test_a_pair_held_closed_in_tension_carries_no_friction_force():
    """One slipping pair whose friction force (10 N) is left over from an earlier
    compression, now in tension: the tension law opens it, the opening frees the piece, so
    it is held back. Held closed in tension the pair carries no friction, so the force goes
    to a token one; without the stale force pushing the piece off, the pair is compressed
    again (the fake structure's normal force is 1 - |F| / 5 N), and the step ends instead of
    raising Unrestrained."""
    from decm_fast.contact.laws import ContactHistory

    class Pairs:
        friction, cohesive = np.array([0.5]), np.array([False])
        length, tensile, shear = np.ones(1), np.full(1, np.nan), np.full(1, np.nan)
        mohr_coulomb = np.zeros(1, dtype=bool)
        points = np.zeros((1, 2))

        def __len__(self):
            return 1

    class Fake:
        pairs = Pairs()

        def r0(self, factor):
            return np.ones(2)

        def held_values(self, factor):
            return np.zeros(2)

        def solve(self, state, offset_t, friction_force, r0, held):
            if state[0] == contact.OPEN:
                return None  # nothing else holds the piece
            lam_n = np.array([1.0 - abs(friction_force[0]) / 5.0])
            lam_t = friction_force.copy() if state[0] == contact.SLIP else np.zeros(1)
            return problem.PairSolution(np.zeros(2), lam_n, lam_t, np.zeros(1), np.zeros(1))

    ps = settle.PairStates(np.array([contact.SLIP]), np.zeros(1, dtype=bool), np.zeros(1),
                           np.array([10.0]), np.zeros(1), np.ones(1))
    history = ContactHistory(method="fake", tol=1e-8)
    sol, _ = settle.settle_step(Fake(), ps, 1, 1.0, history, 1e-8, 100, 1.0)
    assert len(history.refused) == 1 and history.refused[0].new == contact.OPEN
    assert sol.lam_n[0] > 0 and ps.state[0] != contact.OPEN
    assert abs(ps.friction_force[0]) <= 0.5 * sol.lam_n[0] * (1 + 1e-8)
