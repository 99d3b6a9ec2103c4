"""The first kink of an inclined centre crack, by direction rule, against MTS and against the
same rules on the exact field (Westergaard): ``bench/results/kink_table.md``.

A crack 2a at beta to the load axis in a plate 20a wide under uniaxial tension, r/a = 0.02
(tip mesh r/10), the criterion of :func:`decm_fast.analysis.cracking.tip_checks` at the
right tip. Run: ``.venv/bin/python bench/kink_table.py``.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import decm_fast as d
from decm_fast.analysis.cracking import tip_checks

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "tests"))  # the Westergaard oracle lives beside the tests
import westergaard as W  # noqa: E402

A, L, SIGMA, R_OVER_A = 0.01, 0.2, 1e6, 0.02
CONCRETE = d.Material(E=3e10, nu=0.2, f_t=3e6, f_c=30e6)


def plate(beta: float, rule: str, vertex: str = "triangle") -> d.Scene:
    """The plate; ``vertex`` is the vertex stress, named in every column of the table."""
    psi = math.radians(90.0 - beta)
    t = np.array([math.cos(psi), math.sin(psi)])
    c = np.array([L / 2, L / 2])
    return d.Scene(
        grid=d.Grid(rows=3, cols=3, size=(L / 3, L / 3)), mesh=d.MeshOptions(size=0.01),
        materials={"concrete": CONCRETE}, elements=d.Elements(material="concrete"),
        supports=(d.Support(point=(0.0, 0.0), fix=("x", "y")),
                  d.Support(point=(L, 0.0), fix=("y",))),
        loads=(d.Load(kind="traction", edge="top", value=(0.0, SIGMA)),
               d.Load(kind="traction", edge="bottom", value=(0.0, -SIGMA))),
        cracks=(d.Crack(start=tuple(c - A * t), end=tuple(c + A * t)),),
        fracture=d.Fracture(direction=rule, tip_radius=R_OVER_A * A, nucleation=False,
                            vertex_stress=vertex),
        solver=d.SolverOptions(method="monolithic", check=False))


def exact(beta: float) -> tuple:
    Sx, Sy, Txy = W.crack_frame_load(beta, 0.0)
    KI, KII, _ = W.sifs(1.0, Sx, Sy, Txy)
    rules = W.tip_rules(1.0, Sx, Sy, Txy, R_OVER_A)
    return W.mts_angle(KI, KII), rules["max_s1"], rules["max_hoop"]


def pole_on_exact_polygon(beta: float, chk) -> float:
    """The pole rule on the exact stresses at the same polygon's vertices (each vertex its
    own small triangle)."""
    from decm_fast.fracture import leon_a
    from decm_fast.fracture.tips import check_tip

    Sx, Sy, Txy = W.crack_frame_load(beta, 0.0)
    psi = math.radians(90.0 - beta)
    r = R_OVER_A * A
    phi = 2 * np.pi * np.arange(12) / 12
    sx, sy, sxy = W.stresses(A + r * np.exp(1j * phi), A, Sx, Sy, Txy)
    c, s = math.cos(psi), math.sin(psi)
    Rm = np.array([[c, -s], [s, c]])
    S = np.einsum("ij,njk,lk->nil", Rm, np.stack([np.stack([sx, sxy], -1),
                                                 np.stack([sxy, sy], -1)], 1), Rm)
    stress = SIGMA * np.column_stack([S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]])
    eps = 1e-7 * r
    pts = np.repeat(chk.vertices, 3, axis=0) + np.tile([[-eps, -eps], [eps, -eps], [0.0, eps]],
                                                       (12, 1))
    tip = np.array([L / 2, L / 2]) + A * np.array([c, s])
    ref = check_tip(tip, psi, r, 12, "pole", pts, np.arange(36).reshape(12, 3), stress,
                    np.zeros(12, dtype=np.int64), np.array([CONCRETE.f_t]),
                    np.array([leon_a(CONCRETE.f_t, CONCRETE.f_c)]))
    return math.degrees(ref.kink)


def right_tip(checks, beta):
    """The check of the tip at the crack's upper-right end (the one MTS's sign refers to)."""
    for tip in checks:
        if tip.index == 1:  # the branch growing from the seed's end
            return tip.check
    raise RuntimeError("no tip")


def main() -> None:
    rows = []
    t0 = time.perf_counter()
    for beta in (30.0, 45.0, 60.0, 75.0, 90.0):
        mts, pole_exact, hoop_exact = exact(beta)
        chk = {rule: right_tip(tip_checks(plate(beta, rule)), beta) for rule in ("hoop", "pole")}
        nodal = right_tip(tip_checks(plate(beta, "pole", "nodal")), beta)
        split = right_tip(tip_checks(plate(beta, "pole", "split")), beta)
        got = {rule: math.degrees(c.kink) for rule, c in chk.items()}
        rows.append(f"| {beta:g} | {mts:.1f} | {got['hoop']:.1f} | {hoop_exact:.1f} | "
                    f"{got['pole']:.1f} | {math.degrees(nodal.kink):.1f} | "
                    f"{math.degrees(split.kink):.1f} | "
                    f"{pole_on_exact_polygon(beta, chk['pole']):.1f} | {pole_exact:.1f} |")
    text = (
        f"First kink (deg, negative clockwise) of an inclined centre crack, r/a = {R_OVER_A}, "
        "plate 20a, uniaxial tension; measured here with the 12-sided polygon, and the same "
        "rules on the exact field (Westergaard, continuous circle):\n\n"
        "| beta | MTS | hoop (ours) | hoop on the exact field | pole, triangle vertex stress "
        "(ours) | pole, nodal (ours) | pole, split: the default (ours) | pole on the exact "
        "field, same 12-gon | largest sigma_1 on the exact field (continuous) |\n"
        "|---|---|---|---|---|---|---|---|---|\n"
        + "\n".join(rows) + f"\n\n({time.perf_counter() - t0:.0f} s)\n")
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "kink_table.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
