"""Three-point bending of a notched beam: the load at which the notch starts to crack."""

import numpy as np

import decm_fast


def main():
    scene = decm_fast.load_scene(decm_fast.shipped_scene("crack_notched_beam"))
    result = decm_fast.solve(scene)      # load control: the run ends at the first onset
    peak = result.run.cracks.peak        # where and at which load factor the crack started
    P = 120e3 * peak.factor              # the scene's point load is 120 kN
    mat = scene.materials[scene.elements.material]
    K_Ic = np.sqrt(mat.E * mat.G_F)  # the toughness that r is derived from
    W, a, S, B = 1.0, 0.5, 4.0, scene.analysis.thickness
    x = a / W                            # ASTM E399's geometry factor for S = 4 W
    f = 3 * np.sqrt(x) * (1.99 - x * (1 - x) * (2.15 - 3.93 * x + 2.7 * x**2)) / (
        2 * (1 + 2 * x) * (1 - x) ** 1.5)
    P_astm = K_Ic * B * W**1.5 / (S * f)
    print(f"the notch cracks at P = {P / 1e3:.1f} kN ({peak.kind} at {peak.point} m); "
          f"K_Ic = sqrt(E G_F) gives {P_astm / 1e3:.1f} kN by ASTM E399: "
          f"{100 * (P / P_astm - 1):+.1f}%")
    return P, P_astm


if __name__ == "__main__":
    main()
