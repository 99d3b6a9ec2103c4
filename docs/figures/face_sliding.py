"""Draws ``face_sliding.png``: a block cut across by a cohesive crack, its top slid sideways
with its height held (pure sliding of the faces, ``tests/test_face_sliding.py``): the shear
on the faces over f_t against the slip, for Camacho and Ortiz's law as it is (the mode II
energy G_F), with ``G_F_II = 3 G_F`` and ``25 G_F``, and with ``25 G_F`` on Leon's parabola
(``face_strength = "leon"``), which starts at Leon's shear (2.3 f_t here) instead of
beta f_t. Run from the repository root: ``.venv/bin/python docs/figures/face_sliding.py``."""

import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import decm_fast as d  # noqa: E402

E, FT, GF = 3e10, 3e6, 100.0
W = H = 0.1
SLIDE = 2e-3  # m: past the end of every curve drawn


def block(G_F_II: float, strength: str = "effective") -> d.Scene:
    return d.Scene(
        grid=d.Grid(rows=1, cols=1, size=(W, H)), mesh=d.MeshOptions(size=H / 8),
        materials={"matrix": d.Material(E=E, nu=0.0, f_t=FT, f_c=10 * FT, G_F=GF)},
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="displacement", edge="top", value={"x": SLIDE, "y": 0.0}),),
        cracks=(d.Crack(start=(0.0, H / 2), end=(W, H / 2), faces="cohesive"),),
        fracture=d.Fracture(tip_radius=0.01, nucleation=False, faces="cohesive",
                            G_F_II=G_F_II, face_strength=strength, crack_friction=0.0),
        steps=d.Steps(count=200), solver=d.SolverOptions(method="monolithic", check=False))


def curve(res) -> tuple[np.ndarray, np.ndarray]:
    """The faces' mean slip (m) and the shear on them over f_t, per step, from zero."""
    slip, shear = [0.0], [0.0]
    for s in res.steps:
        top = np.flatnonzero(np.isclose(s.model.mesh.points[:, 1], H))
        R = s.model.reactions(s.u, s.loads)
        slip.append(float(np.mean(res.run.cracks.faces.sliding(s.u))))
        shear.append(float(R[2 * top].sum()) / (W * FT))
    return np.abs(slip), np.abs(shear)


def main() -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for G2, strength, label in ((GF, "effective", "G_F_II = G_F (Camacho-Ortiz)"),
                                (3 * GF, "effective", "G_F_II = 3 G_F"),
                                (25 * GF, "effective", "G_F_II = 25 G_F"),
                                (25 * GF, "leon", "G_F_II = 25 G_F, on Leon's parabola")):
        res = d.solve(block(G2, strength))
        s, t = curve(res)
        spent = res.run.cracks.cohesive[-1].dissipated / (G2 * W)
        ax.plot(s * 1e3, t, label=f"{label} (spent {spent:.3f} G_F_II)")
    ax.set_xlabel("slip of the faces (mm)")
    ax.set_ylabel("shear on the faces / f_t")
    ax.set_title("A cohesive face sliding alone")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(Path(__file__).with_suffix(".png"), dpi=120)


if __name__ == "__main__":
    main()
