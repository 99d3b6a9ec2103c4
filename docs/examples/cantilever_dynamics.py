"""The first milliseconds of the shipped explicit cantilever: the stable step and the energy."""

from dataclasses import replace

import decm_fast


def main():
    scene = decm_fast.load_scene(decm_fast.shipped_scene("dynamics_cantilever"))
    scene = replace(scene, dynamics=replace(scene.dynamics, duration=2e-3))  # 2 of its 40 ms
    result = decm_fast.simulate(scene)    # central differences on the time complex
    history = result.summary()["history"]
    names, table = result.probe_table()   # one row per primal instant
    tip = table[:, names.index("tip_uy")]
    print(f"dt = {result.dt:.4g} s = 0.9 of dt_crit {result.dt_crit:.4g} s, "
          f"{history['steps']} steps; tip deflection {tip.min() * 1e3:.3f} mm; energy "
          f"balance {history['balance_relative']:.1e} of the largest term")
    return result.dt, result.dt_crit, history["balance_relative"], tip.min()


if __name__ == "__main__":
    main()
