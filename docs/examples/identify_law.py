"""An effective law identified from a (synthetic) uniaxial compression test, Eqs. 3-6."""

from importlib.resources import files

import decm_fast


def main():
    test = files("decm_fast.scenes.laws") / "synthetic_concrete.csv"
    found = decm_fast.identify(test)   # per row: D = 1 - V/V0, sigma_eff = sigma_bar / (1 - D)
    law = found.law()                  # a decm_fast.Law(kind="effective", ...)
    print(f"E = {found.E / 1e9:.2f} GPa, D up to {found.damage.max():.2f}, sigma_eff up to "
          f"{found.sigma_eff.max() / 1e6:.1f} MPa at {found.strain.max():.1e}")
    print(f"the law at a strain of 1e-3: {law([1e-3])[0] / 1e6:.2f} MPa")
    return found.E, found.damage.max(), found.sigma_eff.max()


if __name__ == "__main__":
    main()
