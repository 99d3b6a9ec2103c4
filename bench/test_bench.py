"""Speed against error, side by side in one run (pytest-benchmark; not part of ``tests/``).

For each workload and grid size: the monolithic CHOLMOD solve (ours, also the reference),
scikit-fem assembly + scipy ``spsolve`` (the peer), the paper's faithful ``decm`` and the
accelerated ``decm-fast`` (BDDC-preconditioned CG), at tolerances 1e-4, 1e-6 and 1e-8, with
the error each reaches against the reference, the time split and the peak memory.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest
from conftest import current_mb, max_size, peak_mb, reset_peak

import decm_fast as d
from decm_fast.scene.workloads import WORKLOADS

SIZES = {"periodic": (4, 8, 16, 32, 64), "random": (4, 8, 16, 32), "touching": (4, 8, 16, 32)}
TOLS = (1e-4, 1e-6, 1e-8)
# beyond these sizes a method does not finish in minutes (faithful decm: 343 outer cycles
# and 21 s at 16 x 16, growing with the rows; SuperLU: minutes beyond 160k DOFs)
LIMIT = {"scikit-fem": 16, "decm": 16, "decm-direct": 32, "monolithic": 64}


def configs():
    out = []
    for wl, sizes in SIZES.items():
        for n in sizes:
            if n > max_size():
                continue
            methods = [("monolithic", None), ("scikit-fem", None)]
            methods += [("decm", t) for t in TOLS] + [("decm-fast", t) for t in TOLS]
            methods += [("decm-direct", None)]
            for m, tol in methods:
                if n <= LIMIT.get(m, 10**9):
                    out.append(pytest.param(wl, n, m, tol, id=f"{wl}-{n}x{n}-{m}"
                                            + (f"-{tol:g}" if tol else "")))
    return out


@pytest.fixture(scope="session", autouse=True)
def warm():
    """Compile/load every kernel once before anything is timed."""
    sc = WORKLOADS["periodic"](2)
    for m in ("monolithic", "decm", "decm-fast", "decm-direct"):
        d.solve(sc, method=m, check=False)


def _skfem_solve(scene):
    """What a scikit-fem user would write: assemble with skfem, condense, spsolve."""
    from scipy.sparse.linalg import spsolve
    from skfem import Basis, BilinearForm, ElementTriP1, ElementVector, MeshTri, asm, condense
    from skfem.helpers import ddot, sym_grad, trace

    from decm_fast.mesh import build_mesh
    from decm_fast.model import Model

    t0 = time.perf_counter()
    gm = build_mesh(scene)
    model = Model(scene, gm)
    t1 = time.perf_counter()
    mesh = MeshTri(gm.points.T.copy(), gm.triangles.T.copy())
    e = ElementVector(ElementTriP1())
    A = None
    for k, name in enumerate(scene.material_names):
        sel = np.flatnonzero(gm.tri_material == k)
        m = scene.materials[name]
        mu = m.E / (2 * (1 + m.nu))
        lam = m.E * m.nu / (1 - m.nu**2)  # plane stress (the workloads' analysis)

        @BilinearForm
        def form(u, v, w, lam=lam, mu=mu):
            eu, ev = sym_grad(u), sym_grad(v)
            return 2 * mu * ddot(eu, ev) + lam * trace(eu) * trace(ev)

        part = asm(form, Basis(mesh, e, elements=sel))
        A = part if A is None else A + part
    basis = Basis(mesh, e)
    perm = np.empty(2 * gm.n_nodes, dtype=np.int64)
    perm[(2 * np.arange(gm.n_nodes)[None, :] + np.arange(2)[:, None]).ravel()] = \
        basis.nodal_dofs.ravel()
    f = np.empty(2 * gm.n_nodes)
    f[perm] = model.global_load(model.loads())
    fixed = perm[np.flatnonzero(model.fixed)]
    t2 = time.perf_counter()
    x = np.zeros(2 * gm.n_nodes)
    interior = np.setdiff1d(np.arange(2 * gm.n_nodes), fixed)
    Ac, fc = condense(A, f, D=fixed)[:2]
    x[interior] = spsolve(Ac.tocsc(), fc)
    t3 = time.perf_counter()
    return x[perm], {"mesh": t1 - t0, "assemble": t2 - t1, "factor": 0.0, "solve": t3 - t2,
                     "total": t3 - t0}


@pytest.mark.parametrize("workload,n,method,tol", configs())
def test_solve(benchmark, records, references, workload, n, method, tol):
    scene = WORKLOADS[workload](n)
    ref = references.get((workload, n))
    if method != "monolithic" and ref is None:
        pytest.skip("no monolithic reference at this size")
    rec = {"workload": workload, "n": n, "elements": n * n, "method": method, "tol": tol}
    base = current_mb()
    reset_peak()
    holder = {}

    def run():
        if method == "scikit-fem":
            holder["u"], holder["timings"] = _skfem_solve(scene)
            holder["iterations"] = 0
            return
        try:
            r = d.solve(scene, method=method, tol=tol, check=False)
        except d.ConvergenceError as err:
            holder["failed"] = err.reason
            holder["iterations"] = len(err.history.gaps)
            return
        holder.update(u=r.u, timings=r.timings, iterations=r.iterations, dofs=r.dofs,
                      factorizations=r.factorizations)

    t0 = time.perf_counter()
    benchmark.pedantic(run, rounds=1, iterations=1, warmup_rounds=0)
    wall = time.perf_counter() - t0
    rec.update(wall=wall, peak_mb=peak_mb(), base_mb=base,
               iterations=holder.get("iterations"), failed=holder.get("failed"))
    if "u" in holder:
        u = holder["u"]
        rec["dofs"] = len(u)
        rec["timings"] = holder["timings"]
        rec["factorizations"] = holder.get("factorizations")
        if method == "monolithic":
            references[(workload, n)] = u
            rec["error"] = 0.0
        else:
            rec["error"] = float(np.abs(u - ref).max() / np.abs(ref).max())
    benchmark.extra_info.update({k: v for k, v in rec.items() if k != "timings"})
    records.append(rec)
    # what the table reports must hold: the paper's scheme diverges where stiff inclusions
    # touch the element sides (detected, by name) and converges elsewhere; every other
    # method converges, the iterative ones to their tol (the faithful decm's error reaches
    # 2.7 tol at 16 x 16: its gap is a twin-node measure), the direct ones to round-off
    if method == "decm" and workload == "touching":
        assert holder.get("failed") == "diverged", holder.get("failed")
        return
    assert holder.get("failed") is None, holder.get("failed")
    assert rec["error"] <= (10 * tol if tol is not None else 1e-8), rec["error"]


def test_assembly_speed_against_scikit_fem(benchmark, records):
    """Numba CSR assembly against scikit-fem's ``asm`` on the same 32 x 32 mesh."""
    from skfem import Basis, ElementTriP1, ElementVector, MeshTri, asm
    from skfem.models.elasticity import linear_elasticity

    from decm_fast.mesh import build_mesh
    from decm_fast.model import Model

    scene = WORKLOADS["periodic"](min(32, max_size()))
    model = Model(scene, build_mesh(scene))
    gm = model.mesh
    model.global_stiffness()  # first call: kernels loaded
    ours = []
    for _ in range(5):
        t = time.perf_counter()
        model.global_stiffness()
        ours.append(time.perf_counter() - t)
    mesh = MeshTri(gm.points.T.copy(), gm.triangles.T.copy())
    basis = Basis(mesh, ElementVector(ElementTriP1()))
    theirs = []

    def skfem():
        t = time.perf_counter()
        asm(linear_elasticity(1.0, 1.0), basis)
        theirs.append(time.perf_counter() - t)

    benchmark.pedantic(skfem, rounds=2, iterations=1)
    rec = {"kind": "assembly", "dofs": 2 * gm.n_nodes, "ours_s": min(ours),
           "skfem_s": min(theirs), "ratio": min(theirs) / min(ours)}
    benchmark.extra_info.update(rec)
    records.append(rec)


@pytest.mark.parametrize("workload,n", [("periodic", 32), ("periodic", 64), ("random", 32)])
def test_peak_memory_in_fresh_processes(records, workload, n):
    """Peak resident set of monolithic and decm-fast, each alone in a new process."""
    if n > max_size():
        pytest.skip("beyond DECM_BENCH_MAX")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = {}
    for method in ("monolithic", "decm-fast"):
        p = subprocess.run([sys.executable, "bench/child.py", workload, str(n), method],
                           cwd=root, capture_output=True, text=True, check=True)
        out[method] = __import__("json").loads(p.stdout.strip().splitlines()[-1])
    rec = {"kind": "memory", "workload": workload, "n": n, "dofs": out["monolithic"]["dofs"],
           "monolithic": out["monolithic"], "decm-fast": out["decm-fast"],
           "ratio": out["decm-fast"]["peak_mb"] / out["monolithic"]["peak_mb"]}
    records.append(rec)
    # both solved the same mesh; each peak counts the solve, above the import's own
    assert out["decm-fast"]["dofs"] == out["monolithic"]["dofs"]
    assert all(r["peak_mb"] > r["base_mb"] for r in out.values())


def test_first_call_jit_cost(records):
    """Import plus a first tiny solve in a fresh process: cold (empty cache) and warm."""
    code = ("import time; t = time.perf_counter(); import decm_fast as d, sys; "
            "from decm_fast.scene import workloads; "
            "d.solve(workloads.periodic(2), method='decm-fast', check=False); "
            "print(time.perf_counter() - t)")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = [float(subprocess.run([sys.executable, "-c", code], env=env, cwd=root,
                                    capture_output=True, text=True, check=True).stdout)
               for _ in range(2)]
    rec = {"kind": "jit", "cold_s": out[0], "warm_s": out[1]}
    records.append(rec)
    assert out[1] < out[0]
