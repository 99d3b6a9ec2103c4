"""The largest equilibrium residual over the steps of each shipped scene, by method.

    .venv/bin/python bench/residuals_table.py > bench/results/residuals.md

tol = 1e-8 (the crack scenes: the tol they ship with); "-" where a method refuses the scene
or does not converge on it (the paper's scheme on touching inclusions, on cracks that need
remeshing).
"""

from pathlib import Path

import decm_fast as d

SCENES = Path(__file__).parent.parent / "scenes"
METHODS = ("monolithic", "decm-fast", "decm-direct", "decm")


def worst(scene, method) -> str:
    try:
        res = d.solve(scene, method=method, check=False)
    except (d.ConvergenceError, d.SceneError, d.SweepPatternError):
        return "-"
    steps = res.run.steps
    return f"{max(s.equilibrium.residual for s in steps):.1e}"


def main():
    print("| scene | " + " | ".join(METHODS) + " |")
    print("|---" * (len(METHODS) + 1) + "|")
    for path in sorted(SCENES.glob("*.toml")):
        scene = d.load_scene(path)
        tol = None if path.stem.startswith("crack_") else 1e-8
        if tol is not None:
            scene = scene.with_solver(tol=tol)
        print(f"| {path.stem} | " + " | ".join(worst(scene, m) for m in METHODS) + " |",
              flush=True)


if __name__ == "__main__":
    main()
