"""The semismooth Newton settle (``[solver] contact = "newton"``): the same laws as the
pair-at-a-time settle, every pair at once, the slipping forces solved with their own
normal forces."""

from pathlib import Path

import numpy as np
import pytest
from conftest import contact_laws_hold

import decm_fast as d
from decm_fast import contact
from decm_fast.contact import newton, problem, splitting

SCENES = Path(__file__).parent.parent / "scenes"
CONTACT = ["contact_friction_blocks", "contact_eccentric_block", "contact_masonry_wall",
           "cohesive_tiles_thermal"]
W, P, MU = 0.05, 1.0e4, 0.3  # the friction blocks: width, pressure, friction


def iterations(res):
    return sum(row["iterations"] for row in res.step_table())


@pytest.fixture(scope="module", params=CONTACT)
def pair(request):
    scene = d.load_scene(SCENES / f"{request.param}.toml").with_solver(method="monolithic")
    return (request.param, d.solve(scene, check=False),
            d.solve(scene.with_solver(contact="newton"), check=False))


def test_newton_ends_where_every_law_holds(pair):
    """On every shipped contact scene, every step meets every contact law to tol; where
    friction does not choose the path (the eccentric block, the tiles) it is the
    pair-at-a-time settle's field; the base carries the same loads; and where many pairs
    change it takes far fewer iterations."""
    name, align, fast = pair
    contact_laws_hold(fast)
    u, u0 = fast.steps[-1].u, align.steps[-1].u
    if name in ("contact_eccentric_block", "cohesive_tiles_thermal"):
        assert np.abs(u - u0).max() <= 1e-10 * np.abs(u0).max()
    # (the tiles' base carries round-off only: a thermal load, self-equilibrated)
    scale = np.abs(align.pair_table()["normal_force"]).max()
    for a, b in zip(align.step_table(), fast.step_table()):
        for edge, R in a["reactions"].items():
            assert np.abs(np.subtract(R, b["reactions"][edge])).max() <= \
                0.01 * max(np.abs(R).max(), 1e-6 * scale)
    if name in ("contact_friction_blocks", "contact_masonry_wall"):
        assert iterations(fast) < iterations(align) / 4
    if name == "contact_masonry_wall":  # path-dependent friction: another admissible state
        assert np.abs(u - u0).max() <= 0.02 * np.abs(u0).max()


def test_the_friction_plateau_is_mu_p_width():
    res = d.solve(d.load_scene(SCENES / "contact_friction_blocks.toml").with_solver(
        method="monolithic", contact="newton"), check=False)
    R = np.array([-row["reactions"]["bottom"][0] for row in res.step_table()])
    sliding = np.array([row["counts"]["stick"] == 0 and row["counts"]["slip"] > 0
                        for row in res.step_table()])
    assert sliding.sum() >= 8
    assert np.abs(R[sliding] / (MU * P * W) - 1).max() < 1e-8  # exact, not within 1%


def test_the_slipping_forces_are_solved_with_their_normal_forces():
    """One coupled solve: every slipping pair's force is mu sense N of the same solve, to
    round-off, whatever forces it is handed, where handing it its own forces back (the
    fixed point of the active set) needs many solves."""
    scene = d.load_scene(SCENES / "contact_masonry_wall.toml").with_solver(method="monolithic")
    res = d.solve(scene, check=False)
    prob = problem.PairProblem(res.model, res.contact.pairs, scene.solver)
    last = res.steps[-1].contact
    state = last.state.copy()
    slip = state == contact.SLIP
    assert slip.sum() > 10
    sense = np.where(last.tangential_force < 0, -1.0, 1.0)
    r0, held = prob.r0(1.0), prob.held_values(1.0)
    sol = newton.coupled_solve(prob, state, np.zeros(len(state)), sense, r0, held)
    lam_n, lam_t = sol.lam_n[slip], sol.lam_t[slip]
    mu = prob.pairs.friction[slip]
    assert np.abs(lam_t - mu * sense[slip] * lam_n).max() <= 1e-10 * np.abs(sol.lam_n).max()
    # the same through the given-force solve: the slipping forces it returns are its own
    again = prob.solve(state, np.zeros(len(state)), sol.lam_t, r0, held)
    assert np.abs(again.u - sol.u).max() <= 1e-10 * np.abs(sol.u).max()


def random_grid(n, seed):
    """An n x n all-contact grid without friction: a random stiffness per block, the left
    edge on rollers, a pressure on the right and the top, and a random point load on the
    top edge, which tilts a top block and opens joints; a convex QP, whose answer is
    unique."""
    rng = np.random.default_rng(seed)
    size = 0.05
    materials = {f"m{k}": d.Material(E=float(E), nu=0.25)
                 for k, E in enumerate(rng.uniform(1e7, 1e8, n * n))}
    overrides = tuple(d.ElementOverride(material=f"m{r * n + c}", rows=(r,), cols=(c,))
                      for r in range(n) for c in range(n))
    x = float(rng.uniform(0.2, 0.8)) * n * size
    return d.Scene(
        grid=d.Grid(rows=n, cols=n, size=(size, size)), mesh=d.MeshOptions(size=0.01),
        materials=materials, elements=d.Elements(material="m0", override=overrides),
        interfaces=(d.Interface(kind="contact", between="all", friction=0.0),),
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(edge="left", fix=("x",))),
        loads=(d.Load(kind="traction", edge="top", value=(0.0, -1e4), constant=True),
               d.Load(kind="traction", edge="right", value=(-5e3, 0.0), constant=True),
               d.Load(kind="point", at=(x, n * size),
                      force=(float(rng.choice([-1, 1])) * 100.0, -3000.0))),
        steps=d.Steps(2), solver=d.SolverOptions(method="monolithic", check=False),
        name=f"random_{n}x{n}_{seed}")


@pytest.mark.parametrize("n, seed", [(2, 0), (3, 5), (4, 2)])
def test_without_friction_newton_gives_the_unique_answer(n, seed):
    scene = random_grid(n, seed)
    align = d.solve(scene)
    fast = d.solve(scene.with_solver(contact="newton"))
    contact_laws_hold(fast)
    assert align.step_table()[-1]["counts"]["open"] > 0  # the point load opens joints
    for a, b in zip(align.steps, fast.steps):
        assert np.abs(a.u - b.u).max() <= 1e-8 * np.abs(a.u).max()


def test_sets_that_cycle_go_on_one_pair_at_a_time(monkeypatch):
    """Where the Newton sets cycle (forced here: every set counts as met before), the
    pair-at-a-time settle goes on from the closest sets met, and every law holds at every
    step."""
    scene = d.load_scene(SCENES / "contact_masonry_wall.toml").with_solver(
        method="monolithic", contact="newton")
    plain = d.solve(scene, check=False)
    real_step = newton.settle_step
    fell = []
    monkeypatch.setattr(newton, "MAX_REPEATS", 0)
    monkeypatch.setattr(newton, "settle_step", lambda *a: fell.append(a[2]) or real_step(*a))
    res = d.solve(scene, check=False)
    contact_laws_hold(res)
    assert fell == [1, 2, 3, 4, 5]
    for a, b in zip(plain.step_table(), res.step_table()):
        assert np.allclose(a["reactions"]["bottom"], b["reactions"]["bottom"], rtol=1e-6)
    # another path through the friction: another admissible state, close by
    u, u0 = res.steps[-1].u, plain.steps[-1].u
    assert np.abs(u - u0).max() <= 0.05 * np.abs(u0).max()


def test_a_piece_left_free_is_unrestrained_as_with_align():
    sc = d.load_scene(SCENES / "contact_friction_blocks.toml")
    sc = d.Scene(**{**sc.__dict__, "interfaces": (
        d.Interface(kind="contact", between="rows", friction=0.0),),
        "loads": (d.Load(kind="traction", edge="top", value=(0.0, -1e4)),
                  d.Load(kind="traction", edge="left", value=(1e3, 0.0)))}).with_solver(
        method="monolithic", contact="newton")
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(sc, check=False)
    assert err.value.reason == "unrestrained"


def test_the_tie_force_operator_balances_every_position():
    """The forces of a cross point's ties (four copies tied in a cycle, which makes one tie
    redundant), one tie alone and one alone at b that feeds the cross point: for net forces
    that ties can carry, the operator's forces carry them exactly."""
    from decm_fast.contact import ties

    ii = np.array([0, 1, 3, 2, 4, 0])
    jj = np.array([1, 3, 2, 0, 5, 6])
    n = 7
    B = np.zeros((n, len(ii)))
    B[jj, np.arange(len(ii))] += 1.0
    B[ii, np.arange(len(ii))] -= 1.0
    R = B @ np.random.default_rng(0).standard_normal(len(ii))
    lam = ties.tie_force_operator(n, ii, jj) @ R
    assert np.abs(B @ lam - R).max() <= 1e-12 * np.abs(R).max()
    assert lam[4] == R[5] and lam[5] == R[6]  # alone at b: the net force there


def test_chattering_under_newton_raises_with_the_pair_history(monkeypatch):
    """Newton hands a step it cannot settle to one change at a time, whose chattering
    test still ends the run: forced here by cycling at once and allowing no change twice."""
    from decm_fast.contact import settle

    monkeypatch.setattr(newton, "MAX_REPEATS", 0)
    monkeypatch.setattr(settle, "MAX_CHANGES", 0)
    scene = d.load_scene(SCENES / "contact_masonry_wall.toml").with_solver(
        method="monolithic", contact="newton")
    with pytest.raises(d.ConvergenceError) as err:
        d.solve(scene, check=False)
    assert err.value.reason == "chattering" and "changed state" in str(err.value)
    last = err.value.history.changes[-1]
    assert err.value.history.pair_history(last.pair)


def test_the_coupled_solve_is_the_same_dense_and_sparse(monkeypatch):
    """The wall's pair system is dense (592 pair DOFs); above DENSE_LIMIT it is sparse and
    the coupled system goes to SuperLU: forced here, the same path and field."""
    scene = d.load_scene(SCENES / "contact_masonry_wall.toml").with_solver(
        method="monolithic", contact="newton")
    dense = d.solve(scene, check=False)
    monkeypatch.setattr(problem, "DENSE_LIMIT", 0)
    sparse = d.solve(scene, check=False)
    assert iterations(sparse) == iterations(dense)
    u, u0 = sparse.steps[-1].u, dense.steps[-1].u
    assert np.abs(u - u0).max() <= 1e-10 * np.abs(u0).max()


@pytest.mark.parametrize("n, seed", [(3, 5), (4, 2)])
def test_without_friction_the_splitting_start_leads_to_the_unique_answer(n, seed,
                                                                         monkeypatch):
    """The splitting's sets forced on a small grid: Newton from them ends at the QP's
    unique answer, as align does."""
    monkeypatch.setattr(splitting, "SPLIT_MIN_PAIRS", 0)
    scene = random_grid(n, seed)
    align = d.solve(scene)
    fast = d.solve(scene.with_solver(contact="newton"))
    assert all(k > 0 for k in fast.history.splitting_per_step)
    contact_laws_hold(fast)
    for a, b in zip(align.steps, fast.steps):
        assert np.abs(a.u - b.u).max() <= 1e-8 * np.abs(a.u).max()


def dry_wall(n):
    base = d.load_scene(SCENES / "contact_masonry_wall.toml")
    return d.Scene(**{**base.__dict__, "grid": d.Grid(rows=n, cols=n, size=(0.05, 0.05))}
                   ).with_solver(method="monolithic", contact="newton", check=False)


def test_the_splitting_start_finds_the_sets_of_a_dry_wall(monkeypatch):
    """The 6 x 6 dry-joint wall (780 pairs): from the splitting's sets Newton needs 1-5
    iterations a step, not 4-13. With friction a step's answer need not be unique: the first
    three steps end 8e-4, 4e-5 and 7e-5 of umax from those Newton reaches alone (every law
    holds in both), the last two at the same answer."""
    start = d.solve(dry_wall(6))
    monkeypatch.setattr(splitting, "SPLIT_MIN_PAIRS", 10 ** 9)
    alone = d.solve(dry_wall(6))
    assert alone.history.splitting_per_step == [0] * 5
    assert all(0 < k <= splitting.MAX_SPLIT for k in start.history.splitting_per_step)
    contact_laws_hold(start)
    assert iterations(start) < 0.5 * iterations(alone)
    gaps = [np.abs(a.u - b.u).max() / np.abs(a.u).max()
            for a, b in zip(alone.steps, start.steps)]
    assert max(gaps) <= 1e-3 and max(gaps[-2:]) <= 1e-8
