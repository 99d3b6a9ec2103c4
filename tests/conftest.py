"""Shared scene builders for the tests: small, fast meshes of the paper's set-up, and a way
to run code under a given number of Numba threads."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import decm_fast as d

MATS = {"matrix": d.Material(E=2.0e7, nu=0.3), "stiff": d.Material(E=2.0e10, nu=0.3)}


def grid_scene(rows=3, cols=3, size=(0.05, 0.05), mesh=0.006, inclusion_size=None,
               radius=None, contrast=1000.0, edge="bottom", loads=None, supports=None,
               widths=None, heights=None, analysis=None, materials=None, **solver):
    """The paper's array with an optional central round inclusion in every element."""
    if widths is not None:
        grid = d.Grid(rows, cols, widths=widths, heights=heights)
    else:
        grid = d.Grid(rows, cols, size=size)
    W, H = grid.extent
    mats = dict(materials or MATS)
    if radius is not None and materials is None:
        mats["stiff"] = d.Material(E=2.0e7 * contrast, nu=0.3)
    inclusions = []
    if radius is not None:
        inclusions = [d.Inclusion(shape="circle", center=(size[0] / 2, size[1] / 2),
                                  radius=radius, material="stiff")]
    if loads is None:
        loads = [d.Load(kind="point", at=(0.0, H), force=(500.0, 0.0))]
    if supports is None:
        supports = [d.Support(edge=edge)]
    kw = {}
    if analysis is not None:
        kw["analysis"] = analysis
    return d.Scene(grid=grid,
                   mesh=d.MeshOptions(size=mesh, inclusion_size=inclusion_size or mesh),
                   materials=mats, inclusions=inclusions, supports=supports, loads=loads,
                   solver=d.SolverOptions(**solver), **kw)


def rel_max(a, b):
    """max |a - b| / max |b|."""
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max())


@pytest.fixture
def scene_builder():
    return grid_scene


def tri_area(points, triangles):
    """Unsigned triangle areas."""
    p = points[triangles]
    return 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))


ROOT = Path(__file__).resolve().parent.parent


def in_numba_threads(code: str, threads: int, tmp_path: Path) -> dict:
    """Run ``code`` in a fresh Python process with ``NUMBA_NUM_THREADS=threads`` and return
    the arrays it stores in the dict ``out`` (it may import this module's helpers).

    Numba reads the variable when it starts, so only a new process really changes the
    thread count; the process first checks that Numba does run that many threads, so a
    comparison of 1 with 2 threads cannot silently compare 1 with 1."""
    script = tmp_path / f"threads_{threads}.py"
    npz = tmp_path / f"threads_{threads}.npz"
    script.write_text(
        f"import sys; sys.path.insert(0, {str(ROOT / 'tests')!r})\n"
        "import numba, numpy as np\n"
        f"assert numba.config.NUMBA_NUM_THREADS == {threads}, numba.config.NUMBA_NUM_THREADS\n"
        f"assert numba.get_num_threads() == {threads}, numba.get_num_threads()\n"
        "out = {}\n" + textwrap.dedent(code) + f"\nnp.savez({str(npz)!r}, **out)\n")
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
    p = subprocess.run([sys.executable, str(script)], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    with np.load(npz) as data:
        return {k: data[k] for k in data.files}


def contact_laws_hold(res, tol=1e-8):
    """Every contact law within tol at every step of ``res``: no overlap, no tension or
    force where open, no Coulomb excess, no slipping pair short of mu |N|."""
    for s in range(len(res.steps)):
        q = res.contact_quality(s)
        assert q["max_compenetration_relative"] <= tol
        assert q["max_tension_in_contact"] == 0.0 and q["max_force_on_open_pairs"] == 0.0
        assert q["max_coulomb_excess_relative"] <= 1.01 * tol
        assert q["max_slip_shortfall_relative"] <= 1.01 * tol
