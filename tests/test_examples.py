"""The examples the documentation shows (docs/examples/*.py) run, and give their numbers.

Each example has a ``main()`` that prints what the page shows and returns the numbers it
printed; the checks below pin them, so that a documented example cannot rot (scikit-fem's
habit). Every file in docs/examples must have a check here.
"""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "docs" / "examples"


def solve_demo(out):
    decm, fast, umax, apart = out
    assert decm == 37 and fast == 10  # outer cycles to 1e-8; CG iterations with edge averages
    assert umax == pytest.approx(3.435028e-4, rel=1e-6)
    assert apart < 1e-8


def solver_protocol(out):
    before, after, coarse, umax = out
    # one element again; the coarse problem's factorization updated in that element's rows
    assert (before, after, coarse) == (9, 1, 0)
    assert umax == pytest.approx(3.179042e-4, rel=1e-6)


def contact_plateau(out):
    plateau, iterations = out
    assert plateau == pytest.approx(0.3 * 1e4 * 0.05, rel=1e-8)  # mu p W = 150 N
    assert iterations == 96


def notched_beam(out):
    P, P_astm = out
    assert P_astm == pytest.approx(72.73e3, rel=1e-3)
    assert P == pytest.approx(75.2e3, abs=50)  # 3.4% above the ASTM E399 load


def identify_law(out):
    E, damage, sigma_eff = out
    assert E == pytest.approx(33.59e9, rel=1e-3)
    assert damage == pytest.approx(0.70, abs=0.005)
    assert sigma_eff == pytest.approx(93.8e6, rel=1e-3)


def masonry_wall(out):
    H, debonded = out
    assert H == pytest.approx(9.90e3, rel=1e-3)
    assert debonded == 52  # 54 while Pairs.length gave some pairs another pair's length


def cantilever_dynamics(out):
    dt, dt_crit, balance, tip = out
    assert dt == pytest.approx(0.9 * dt_crit, rel=1e-12)
    assert dt_crit == pytest.approx(9.859049e-7, rel=1e-6)
    assert balance < 1e-8
    assert tip == pytest.approx(-0.947e-3, rel=1e-3)


CHECKS = {f.__name__: f for f in (solve_demo, solver_protocol, contact_plateau, notched_beam,
                                  identify_law, masonry_wall, cantilever_dynamics)}


def test_every_example_has_a_check():
    assert {p.stem for p in EXAMPLES.glob("*.py")} == set(CHECKS)


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_example(name, capsys):
    main = runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name=name)["main"]
    out = main()
    assert capsys.readouterr().out.strip(), "an example prints what its page shows"
    CHECKS[name](out)
