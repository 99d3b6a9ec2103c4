"""A block on a block in Coulomb contact, driven sideways: the friction plateau mu p W."""

import decm_fast


def main():
    scene = decm_fast.load_scene(decm_fast.shipped_scene("contact_friction_blocks"))
    result = decm_fast.solve(scene, method="decm-fast")
    rows = result.step_table()        # per load step: factor, iterations, pair counts, ...
    for row in rows:
        print(f"step {row['step']:2d}: top reaction {row['reactions']['top'][0]:8.3f} N, "
              f"{row['counts']['slip']} slip, {row['counts']['open']} open")
    quality = result.contact_quality()  # compenetration, complementarity, Coulomb residuals
    print(f"{result.history.iterations} contact iterations, Coulomb excess "
          f"{quality['max_coulomb_excess_relative']:.1e} of the largest interface force")
    return rows[-1]["reactions"]["top"][0], result.history.iterations


if __name__ == "__main__":
    main()
