"""Shared scene builders for the tests: small, fast meshes of the paper's set-up."""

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
