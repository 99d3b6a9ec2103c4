"""The squeezed plate the crack contact tests share: 3 x 3 elements, 150 mm square, pressed
along y by its top edge (displacement control), strengths far above the stresses (nothing
grows): only the given cracks' faces, and the interfaces, carry the contact."""

from __future__ import annotations

import decm_fast as d

L = 0.15  # the plate's side (m)


def squeezed_plate(cracks, friction: float, method: str = "monolithic",
                   interfaces=()) -> d.Scene:
    """The plate with ``cracks`` (``d.Crack``), their Coulomb ``friction``, and
    ``interfaces`` joining its elements; two load steps."""
    return d.Scene(
        grid=d.Grid(rows=3, cols=3, size=(L / 3, L / 3)), mesh=d.MeshOptions(size=0.01),
        materials={"matrix": d.Material(E=3e10, nu=0.2, f_t=3e9, f_c=3e10)},
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",)),
                  d.Support(point=(0.0, L), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value={"y": -1e-5}),),
        interfaces=tuple(interfaces), cracks=tuple(cracks),
        fracture=d.Fracture(crack_friction=friction, tip_radius=0.004, nucleation=False),
        steps=d.Steps(count=2), solver=d.SolverOptions(method=method, check=False))
