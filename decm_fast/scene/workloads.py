"""The benchmark workloads as scenes: periodic, random (non-periodic) and touching inclusions,
shared by ``bench/`` and the tests.

Every workload is the paper's axial case (Section 3.3): round stiff inclusions (contrast
1000) in 50 mm elements, base clamped, p_y = 10 kN/m^2 on top. The mesh sizes give about
340 nodes per element (32 x 32 elements: about 0.66M DOFs).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import spec as d

L = 0.05
MESH = {"size": 0.006, "inclusion_size": 0.0024}
MATERIALS = {"matrix": d.Material(E=2.0e7, nu=0.3), "stiff": d.Material(E=2.0e10, nu=0.3)}


def _scene(n, inclusions, name, mesh=None):
    return d.Scene(grid=d.Grid(n, n, size=(L, L)), mesh=d.MeshOptions(**(mesh or MESH)),
                   materials=MATERIALS, inclusions=inclusions,
                   supports=[d.Support(edge="bottom")],
                   loads=[d.Load(kind="traction", edge="top", value=(0.0, 1.0e4))], name=name)


def periodic(n: int) -> d.Scene:
    """The same element everywhere: R = 12.5 mm at the centre."""
    inc = d.Inclusion(shape="circle", center=(L / 2, L / 2), radius=0.0125, material="stiff")
    return _scene(n, [inc], f"periodic_{n}x{n}")


def random(n: int, seed: int = 0) -> d.Scene:
    """One inclusion per element with random radius (6-16 mm) and position: no two alike."""
    rng = np.random.default_rng(seed)
    incs = []
    for r in range(n):
        for c in range(n):
            R = rng.uniform(0.006, 0.016)
            m = R + 0.003  # keep matrix between inclusion and sides
            cx, cy = rng.uniform(m, L - m, size=2)
            incs.append(d.Inclusion(shape="circle", center=(float(cx), float(cy)), radius=float(R),
                                    material="stiff", elements=[(r, c)]))
    return _scene(n, incs, f"random_{n}x{n}")


def touching(n: int) -> d.Scene:
    """The hard case: R = 25 mm, each inclusion touches all four sides of its element."""
    inc = d.Inclusion(shape="circle", center=(L / 2, L / 2), radius=0.025, material="stiff")
    return _scene(n, [inc], f"touching_{n}x{n}",
                  mesh={"size": 0.006, "inclusion_size": 0.003})


WORKLOADS = {"periodic": periodic, "random": random, "touching": touching}


def cracked_periodic(n: int, max_increments: int = 12) -> d.Scene:
    """The periodic workload with strengths in the matrix (f_t = 20 kPa; the inclusions never
    crack), an edge crack from the left side across n/2 elements at 0.7 of a row's height,
    and the top pulled in displacement control: the tip grows along the row, one increment
    (r / 2 = 2 mm) at a time, for ``max_increments`` increments in the one load step."""
    base = periodic(n)
    H = n * L
    y0 = H / 2 + 0.2 * L
    matrix = d.Material(E=2.0e7, nu=0.3, f_t=2.0e4, f_c=2.0e5)
    return replace(
        base, materials={"matrix": matrix, "stiff": base.materials["stiff"]},
        supports=(d.Support(edge="bottom", fix=("y",)), d.Support(point=(0.0, 0.0), fix=("x",)),
                  d.Support(point=(0.0, H), fix=("x",))),
        loads=(d.Load(kind="displacement", edge="top", value={"y": 2e-3 * H}),),
        cracks=(d.Crack(start=(0.0, y0), end=((n // 2 - 0.3) * L, y0)),),
        fracture=d.Fracture(tip_radius=0.004, max_increments=max_increments, nucleation=False),
        name=f"cracked_periodic_{n}x{n}")


def mortar_law(E: float = 3.0e10, linear_to: float = 3e-4, scale: float = 2e-3,
               last: float = 8e-3, points: int = 12) -> d.Law:
    """An effective law in compression: linear up to ``linear_to``, then the secant modulus
    ``E / (1 + (eps - linear_to) / scale)`` (strictly increasing, its secant falling), at
    ``points`` strains from ``linear_to`` to ``last``."""
    eps = np.concatenate([[0.0], np.linspace(linear_to, last, points)])
    sig = E * eps / (1.0 + np.maximum(eps - linear_to, 0.0) / scale)
    return d.Law(kind="effective", strain=eps.tolist(), stress=sig.tolist())


def composite_law(n: int, strain: float = 3e-3, count: int = 1, method: str = "decm-fast",
                  secant: str = "refactorize", tol: float = 1e-8,
                  mesh: dict | None = None) -> d.Scene:
    """The periodic grid with a mortar matrix that follows an effective law
    (:func:`mortar_law`, E = 30 GPa) around linear aggregates (70 GPa, R = 12.5 mm), base
    clamped, the top driven down by an average ``strain`` (and sideways by 1/15 of it) in
    ``count`` load steps: the matrix's secant moduli fall to a fifth of E between the
    aggregates."""
    H = n * L
    inc = d.Inclusion(shape="circle", center=(L / 2, L / 2), radius=0.0125, material="stiff")
    return d.Scene(grid=d.Grid(n, n, size=(L, L)),
                   mesh=d.MeshOptions(**(mesh or {"size": 0.005, "inclusion_size": 0.0025})),
                   materials={"matrix": d.Material(E=3.0e10, nu=0.2, law=mortar_law()),
                              "stiff": d.Material(E=7.0e10, nu=0.2)},
                   inclusions=[inc], supports=[d.Support(edge="bottom")],
                   loads=[d.Load(kind="displacement", edge="top",
                                 value=(strain * H / 15, -strain * H))],
                   steps=d.Steps(count),
                   solver=d.SolverOptions(method=method, secant=secant, tol=tol),
                   name=f"composite_law_{n}x{n}")
