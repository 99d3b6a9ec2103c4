"""Solve the demo scene with the paper's scheme and with decm-fast (the README's example)."""

import numpy as np

import decm_fast


def main(out=None):
    scene = decm_fast.load_scene(decm_fast.shipped_scene("paper_3x3_inclusions"))
    result = decm_fast.solve(scene)                    # method="decm", the scene's default
    fast = decm_fast.solve(scene, method="decm-fast")  # BDDC-CG on the twin nodes
    umax = np.linalg.norm(result.displacement, axis=1).max()  # (N, 2) nodal values
    gap = np.abs(fast.displacement - result.displacement).max() / umax
    print(f"decm: {result.history.iterations} cycles, decm-fast: "
          f"{fast.history.iterations} iterations, umax {umax:.6e} m, apart {gap:.1e}")
    if out is not None:
        result.write(out)                              # result.vtu, summary.json, *.png
    return result.history.iterations, fast.history.iterations, umax, gap


if __name__ == "__main__":
    main()
