"""The monolithic reference against scikit-fem (assembly, loads and solve) on the same mesh."""

import numpy as np
import pytest
from conftest import grid_scene, rel_max
from skfem import (
    Basis,
    ElementTriP1,
    ElementVector,
    FacetBasis,
    LinearForm,
    MeshTri,
    asm,
    condense,
    solve,
)
from test_kernels import skfem_stiffness

import decm_fast as d
from decm_fast.mesh import build_mesh
from decm_fast.model import Model
from decm_fast.solvers import MonolithicSolver


@pytest.mark.parametrize("analysis", ["plane_stress", "plane_strain"])
def test_monolithic_equals_skfem(analysis):
    loads = [d.Load(kind="traction", edge="top", value=(2.0e3, -1.0e4)),
             d.Load(kind="body", value=(0.0, -2.4e4)),
             d.Load(kind="point", at=(0.0, 0.1), force=(300.0, 0.0))]
    scene = grid_scene(2, 3, mesh=0.006, radius=0.01, inclusion_size=0.003, loads=loads,
                       analysis=d.Analysis(type=analysis, thickness=0.5))
    gm = build_mesh(scene)
    model = Model(scene, gm)
    solver = MonolithicSolver(model, scene.solver)
    u = solver.solve(model.loads(), model.prescribed())

    # scikit-fem: its own stiffness and its own load vectors, in our DOF order
    mesh = MeshTri(gm.points.T.copy(), gm.triangles.T.copy())
    e = ElementVector(ElementTriP1())
    basis = Basis(mesh, e)
    perm = np.empty(2 * gm.n_nodes, dtype=np.int64)
    perm[(2 * np.arange(gm.n_nodes)[None, :] + np.arange(2)[:, None]).ravel()] = \
        basis.nodal_dofs.ravel()
    A = skfem_stiffness(gm.points, gm.triangles, gm.tri_material, scene)
    t = scene.analysis.thickness
    H = scene.grid.extent[1]
    top = mesh.facets_satisfying(lambda x: np.isclose(x[1], H))
    fb = FacetBasis(mesh, e, facets=top)
    trac = asm(LinearForm(lambda v, w: t * (2.0e3 * v[0] - 1.0e4 * v[1])), fb)
    body = asm(LinearForm(lambda v, w: t * (-2.4e4) * v[1]), basis)
    f = (trac + body)[perm]
    node = gm.hard_nodes[(0.0, 0.1)]
    f[2 * node] += 300.0
    assert rel_max(model.global_load(model.loads()), f) < 1e-12
    bottom = np.flatnonzero(np.isclose(gm.points[:, 1], 0.0))
    fixed = np.concatenate([2 * bottom, 2 * bottom + 1])
    ref = solve(*condense(A, f, D=fixed))
    assert rel_max(u, ref) < 1e-10
    # the reactions balance the applied loads
    r = solver.reactions(u, model.loads())
    R = np.where(model.fixed, r, 0.0).reshape(-1, 2).sum(0)
    assert np.allclose(R, -f.reshape(-1, 2).sum(0), rtol=1e-9, atol=1e-9 * np.abs(f).sum())
