"""Draws ``crack_control_bar.png``: a bar cut by one cohesive crack (G_F = 0.03 N/m, longer
than E w_c / f_t) pulled under the opening control: its stress against the crack's opening
over the law, and its elongation step by step, which falls past the peak (the snap-back
the displacement control of the same scene stops at). Run from the repository root:
``.venv/bin/python docs/figures/crack_control_bar.py``."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import decm_fast as d  # noqa: E402
from decm_fast.contact.softening import Softening  # noqa: E402

L, H, E, FT, GF = 0.3, 0.1, 3e10, 3e6, 0.03


def bar(control: d.Control | None, count: int) -> d.Scene:
    # pulled to about 3.3 times the elastic elongation at f_t (as the tests' bar)
    return d.Scene(
        grid=d.Grid(rows=1, cols=3, size=(L / 3, H)), mesh=d.MeshOptions(size=H / 8),
        materials={"matrix": d.Material(E=E, nu=0.0, f_t=FT, f_c=10 * FT, G_F=GF)},
        supports=(d.Support(edge="left", fix=("x",)), d.Support(point=(0.0, 0.0), fix=("y",)),
                  d.Support(point=(L, 0.0), fix=("y",))),
        loads=(d.Load(kind="displacement", edge="right", value={"x": 1e-4}),),
        cracks=(d.Crack(start=(L / 2, 0.0), end=(L / 2, H), faces="cohesive"),),
        fracture=d.Fracture(tip_radius=0.01, nucleation=False, faces="cohesive",
                            softening="linear"),
        steps=d.Steps(count=count, control=control),
        solver=d.SolverOptions(method="monolithic", check=False))


def curve(res):
    """Per step: the elongation, the bar's stress and the crack's mean opening."""
    out = []
    for st in res.steps:
        right = np.flatnonzero(np.isclose(st.model.mesh.points[:, 0], L))
        out.append((st.u[2 * right[0]], st.model.reactions(st.u, st.loads)[2 * right].sum() / H,
                    res.run.cracks.faces.opening(st.u).mean()))
    return np.array(out).T


def main():
    law = Softening("linear", FT, GF)
    res = d.solve(bar(d.Control(kind="opening", increment=0.15 * law.w_c), 60))
    u, s, w = curve(res)
    try:
        d.solve(bar(None, 10))
        stopped = "ran through"
    except d.ConvergenceError as err:
        stopped = "stops: " + str(err).split(":")[0]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.6, 3.8))
    ww = np.linspace(0.0, 1.2 * law.w_c, 200)
    a.plot(ww * 1e9, law.traction(ww) / 1e6, color="0.6", lw=4, alpha=0.5, label="the law")
    a.plot(w * 1e9, s / 1e6, "o", ms=3, color="C0", label="opening control (run)")
    a.set_xlabel("crack opening w (nm)")
    a.set_ylabel("stress in the bar (MPa)")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    k = np.arange(1, len(u) + 1)
    b.plot(k, u * 1e6, "o-", ms=3, color="C0", label="opening control (run)")
    b.set_xlabel("load step")
    b.set_ylabel("elongation u (um)")
    b.set_title(f"past the peak the elongation falls: the displacement control {stopped}",
                fontsize=8)
    b.legend(fontsize=8)
    b.grid(alpha=0.3)
    fig.suptitle(f"a bar cut by one cohesive crack, G_F = {GF:g} N/m (w_c = "
                 f"{law.w_c * 1e9:.0f} nm, L = {L:g} m > E w_c / f_t)", fontsize=9)
    out = Path(__file__).with_name("crack_control_bar.png")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main()
