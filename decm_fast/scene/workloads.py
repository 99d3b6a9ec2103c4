"""The benchmark workloads as scenes: periodic, random (non-periodic) and touching inclusions,
shared by ``bench/`` and the tests.

Every workload is the paper's axial case (Section 3.3): round stiff inclusions (contrast
1000) in 50 mm elements, base clamped, p_y = 10 kN/m^2 on top. The mesh sizes give about
340 nodes per element (32 x 32 elements: about 0.66M DOFs).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .boundary import Load, Support
from .domain import ElementOverride, Elements, Grid, Inclusion, MeshOptions
from .fracture import Crack, Fracture
from .materials import Law, Material
from .options import SolverOptions, Steps
from .spec import Scene

L = 0.05
MESH = {"size": 0.006, "inclusion_size": 0.0024}
MATERIALS = {"matrix": Material(E=2.0e7, nu=0.3), "stiff": Material(E=2.0e10, nu=0.3)}


def _scene(n, inclusions, name, mesh=None):
    return Scene(grid=Grid(n, n, size=(L, L)), mesh=MeshOptions(**(mesh or MESH)),
                   materials=MATERIALS, inclusions=inclusions,
                   supports=[Support(edge="bottom")],
                   loads=[Load(kind="traction", edge="top", value=(0.0, 1.0e4))], name=name)


def periodic(n: int) -> Scene:
    """The same element everywhere: R = 12.5 mm at the centre."""
    inc = Inclusion(shape="circle", center=(L / 2, L / 2), radius=0.0125, material="stiff")
    return _scene(n, [inc], f"periodic_{n}x{n}")


def random(n: int, seed: int = 0) -> Scene:
    """One inclusion per element with random radius (6-16 mm) and position: no two alike."""
    rng = np.random.default_rng(seed)
    incs = []
    for r in range(n):
        for c in range(n):
            R = rng.uniform(0.006, 0.016)
            m = R + 0.003  # keep matrix between inclusion and sides
            cx, cy = rng.uniform(m, L - m, size=2)
            incs.append(Inclusion(shape="circle", center=(float(cx), float(cy)), radius=float(R),
                                    material="stiff", elements=[(r, c)]))
    return _scene(n, incs, f"random_{n}x{n}")


def touching(n: int) -> Scene:
    """The hard case: R = 25 mm, each inclusion touches all four sides of its element."""
    inc = Inclusion(shape="circle", center=(L / 2, L / 2), radius=0.025, material="stiff")
    return _scene(n, [inc], f"touching_{n}x{n}",
                  mesh={"size": 0.006, "inclusion_size": 0.003})


WORKLOADS = {"periodic": periodic, "random": random, "touching": touching}


def cracked_periodic(n: int, max_increments: int = 12) -> Scene:
    """The periodic workload with strengths in the matrix (f_t = 20 kPa; the inclusions never
    crack), an edge crack from the left side across n/2 elements at 0.7 of a row's height,
    and the top pulled in displacement control: the tip grows along the row, one increment
    (r / 2 = 2 mm) at a time, for ``max_increments`` increments in the one load step."""
    base = periodic(n)
    H = n * L
    y0 = H / 2 + 0.2 * L
    matrix = Material(E=2.0e7, nu=0.3, f_t=2.0e4, f_c=2.0e5)
    return replace(
        base, materials={"matrix": matrix, "stiff": base.materials["stiff"]},
        supports=(Support(edge="bottom", fix=("y",)), Support(point=(0.0, 0.0), fix=("x",)),
                  Support(point=(0.0, H), fix=("x",))),
        loads=(Load(kind="displacement", edge="top", value={"y": 2e-3 * H}),),
        cracks=(Crack(start=(0.0, y0), end=((n // 2 - 0.3) * L, y0)),),
        fracture=Fracture(tip_radius=0.004, max_increments=max_increments, nucleation=False),
        name=f"cracked_periodic_{n}x{n}")


def mortar_law(E: float = 3.0e10, linear_to: float = 3e-4, scale: float = 2e-3,
               last: float = 8e-3, points: int = 12) -> Law:
    """An effective law in compression: linear up to ``linear_to``, then the secant modulus
    ``E / (1 + (eps - linear_to) / scale)`` (strictly increasing, its secant falling), at
    ``points`` strains from ``linear_to`` to ``last``."""
    eps = np.concatenate([[0.0], np.linspace(linear_to, last, points)])
    sig = E * eps / (1.0 + np.maximum(eps - linear_to, 0.0) / scale)
    return Law(kind="effective", strain=eps.tolist(), stress=sig.tolist())


def composite_law(n: int, strain: float = 3e-3, count: int = 1, method: str = "decm-fast",
                  secant: str = "refactorize", tol: float = 1e-8,
                  mesh: dict | None = None) -> Scene:
    """The periodic grid with a mortar matrix that follows an effective law
    (:func:`mortar_law`, E = 30 GPa) around linear aggregates (70 GPa, R = 12.5 mm), base
    clamped, the top driven down by an average ``strain`` (and sideways by 1/15 of it) in
    ``count`` load steps: the matrix's secant moduli fall to a fifth of E between the
    aggregates."""
    H = n * L
    inc = Inclusion(shape="circle", center=(L / 2, L / 2), radius=0.0125, material="stiff")
    return Scene(grid=Grid(n, n, size=(L, L)),
                   mesh=MeshOptions(**(mesh or {"size": 0.005, "inclusion_size": 0.0025})),
                   materials={"matrix": Material(E=3.0e10, nu=0.2, law=mortar_law()),
                              "stiff": Material(E=7.0e10, nu=0.2)},
                   inclusions=[inc], supports=[Support(edge="bottom")],
                   loads=[Load(kind="displacement", edge="top",
                                 value=(strain * H / 15, -strain * H))],
                   steps=Steps(count),
                   solver=SolverOptions(method=method, secant=secant, tol=tol),
                   name=f"composite_law_{n}x{n}")


def synthetic_concrete():
    """The identification of the shipped synthetic concrete test
    (``scenes/laws/synthetic_concrete.csv``, :func:`~decm_fast.scene.identify`)."""
    from importlib import resources

    from .identify import identify

    return identify(resources.files("decm_fast.scenes.laws") / "synthetic_concrete.csv")


def concrete_prism(slenderness: float, width: float = 0.1, platen: float = 0.02,
                   platen_friction: float = 0.3, strain: float = 2.5e-3, count: int = 40,
                   mesh: float = 0.01, tip_radius: float = 0.02, clearance: float = 1.0,
                   law: bool = True, method: str = "monolithic",
                   max_increments: int = 200, contact: str = "active-set") -> Scene:
    """A concrete prism ``width`` wide and ``slenderness * width`` tall, squeezed in
    displacement control between two steel platens (``platen`` thick, E = 200 GPa) to the
    average strain ``strain`` over ``count`` steps (plane stress, 1 m thick).

    The concrete is the shipped synthetic test's: E and the effective law identified from it
    (``law``: else linear), its average strength f_cm as Leon's f_c, f_t = f_c / 10 and
    G_F = 100 N/m. The platens hold the prism through Coulomb friction (``platen_friction``)
    on two initial cracks along its ends; closed concrete cracks have the default crack
    friction (0.6). The bottom platen rests on a clamped base; the top one is driven down,
    held along x. Pieces the cracks cut out that nothing holds come off
    (``loose_pieces = "remove"``). The crack faces settle all at once (``contact``: the
    prism stands on hundreds of face pairs, which one change at a time takes minutes)."""
    ident = synthetic_concrete()
    f_c = ident.peak_average[0]
    concrete = Material(E=ident.E, nu=0.2, f_t=0.1 * f_c, f_c=f_c, G_F=100.0,
                          law=ident.law() if law else Law())
    h = slenderness * width
    rows = max(1, round(h / 0.05))
    heights = [platen] + [h / rows] * rows + [platen]
    top = platen + h
    return Scene(
        grid=Grid(rows=rows + 2, cols=1, widths=[width], heights=heights),
        mesh=MeshOptions(size=mesh),
        materials={"concrete": concrete, "steel": Material(E=2.0e11, nu=0.3)},
        elements=Elements(material="concrete", override=(
            ElementOverride(material="steel", rows=(0, rows + 1)),)),
        supports=(Support(edge="bottom", fix=("x", "y")),),
        loads=(Load(kind="displacement", edge="top", value=(0.0, -strain * h)),),
        cracks=(Crack(start=(0.0, platen), end=(width, platen), friction=platen_friction),
                Crack(start=(0.0, top), end=(width, top), friction=platen_friction)),
        fracture=Fracture(tip_radius=tip_radius, increment=tip_radius,
                            max_increments=max_increments, clearance=clearance,
                            loose_pieces="remove"),
        steps=Steps(count=count),
        solver=SolverOptions(method=method, check=False, contact=contact),
        name=f"concrete_prism_h{slenderness:g}d")
