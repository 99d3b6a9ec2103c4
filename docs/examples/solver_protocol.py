"""The run model: one solver object kept while the model changes element by element."""

import numpy as np

import decm_fast
from decm_fast.mesh import build_mesh
from decm_fast.model import Model


def main():
    scene = decm_fast.load_scene(decm_fast.shipped_scene("paper_3x3_inclusions"))
    model = Model(scene, build_mesh(scene))
    solver = decm_fast.make_solver(model, decm_fast.SolverOptions(method="decm-fast"))
    u = solver.solve(model.loads(), model.prescribed())  # loads and prescribed values
    r = solver.reactions(u, model.loads())                # K u - f on the global DOFs
    before = solver.factorizations

    # the middle element goes soft: only it is factorized again
    changed = model.set_material([4], "matrix", decm_fast.Material(E=1e7, nu=0.3))
    done = solver.update(changed)
    soft = solver.solve(model.loads(), model.prescribed())
    print(f"{before} element factorizations; after the change {done.factorizations} more, "
          f"and {done.global_factorizations} of the coarse problem; "
          f"umax {np.abs(u).max():.6e} -> {np.abs(soft).max():.6e} m, "
          f"{solver.history.iterations} CG iterations, reaction sum {r.sum():.3e} N")
    return before, done.factorizations, done.global_factorizations, np.abs(soft).max()


if __name__ == "__main__":
    main()
