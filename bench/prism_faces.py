"""The concrete prisms of ``bench/test_prism_bench.py`` with cohesive faces that have a mode
II energy (``[fracture] G_F_II``) and Leon's strength (``face_strength = "leon"``): what
each variant does past its first crack, on a coarser prism (20 mm mesh, r = 40 mm, linear
concrete, 40 displacement steps to an average strain of 2.5e-3, monolithic; the opening
control's variant 120 steps, an advance of 2 um growing to 40 um). G_F_II = 2500 N/m is 25
times the concrete's G_F, the ratio Bazant and Pfeiffer (1986) found for concrete in
shear. ``bench/results/prism_faces.md``; the table of ``docs/validation/prism.md``. Run:
``.venv/bin/python bench/prism_faces.py`` (a few minutes).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

import decm_fast as d
from decm_fast.scene.workloads import concrete_prism

RESULTS = Path(__file__).parent / "results"
G_F_II = 2500.0  # N/m: 25 G_F


def prism(slenderness: float, G_F_II: float | None, strength: str,
          control: bool = False) -> d.Scene:
    """The coarse prism with cohesive faces of the given mode II energy and strength."""
    scene = concrete_prism(slenderness, law=False, mesh=0.02, tip_radius=0.04)
    scene = dataclasses.replace(scene, fracture=dataclasses.replace(
        scene.fracture, faces="cohesive", G_F_II=G_F_II, face_strength=strength))
    if control:
        scene = dataclasses.replace(scene, steps=d.Steps(count=120, control=d.Control(
            kind="opening", increment=2e-6, max_increment=4e-5)))
    return scene


VARIANTS = (
    ("h/d = 2", "cohesive, as before", prism(2, None, "effective")),
    ("h/d = 2", "G_F_II, effective strength", prism(2, G_F_II, "effective")),
    ("h/d = 2", "G_F_II, Leon's strength", prism(2, G_F_II, "leon")),
    ("h/d = 2", "G_F_II, Leon's strength, the opening control", prism(2, G_F_II, "leon", True)),
    ("h/d = 1", "G_F_II, Leon's strength", prism(1, G_F_II, "leon")),
)


def outcome(scene: d.Scene) -> tuple[str, float]:
    """What the run does (its end, or the error that stopped it) and its seconds."""
    t0 = time.perf_counter()
    try:
        res = d.solve(scene)
    except d.ConvergenceError as err:
        return f"stops: {str(err).splitlines()[0][:160]}", time.perf_counter() - t0
    seconds = time.perf_counter() - t0
    curve = res.load_curve()
    stress = np.abs(curve.load) / (scene.grid.widths[0] * scene.materials["concrete"].f_c)
    k = int(np.argmax(stress))
    return (f"all {len(res.steps)} steps; peak {stress[k]:.3f} f_cm at step {k + 1}, "
            f"{stress[-1]:.3f} at the end, {len(res.run.cracks.cracks) - 2} cracks", seconds)


def main() -> None:
    rows = ["| prism | faces | what it does | seconds |", "|---|---|---|---|"]
    for name, faces, scene in VARIANTS:
        what, seconds = outcome(scene)
        rows.append(f"| {name} | {faces} | {what} | {seconds:.0f} |")
        print(rows[-1], flush=True)
    (RESULTS / "prism_faces.md").write_text(
        "# The concrete prisms with a mode II energy and Leon's strength on the faces\n\n"
        "`.venv/bin/python bench/prism_faces.py` (module docstring), one run each.\n\n"
        + "\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
