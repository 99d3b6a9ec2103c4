"""Write ``synthetic_concrete.csv``: a SYNTHETIC uniaxial compression test for ``decm identify``.

No specimen was tested. The average curve is the fib Model Code 2010 compressive stress-strain
curve for a C30/37-like concrete,

    sigma_bar / f_cm = (k eta - eta^2) / (1 + (k - 2) eta),  eta = eps / eps_c1,
    k = E_ci eps_c1 / f_cm,

with f_cm = 38 MPa, E_ci = 33.6 GPa, eps_c1 = 2.3e-3, up to eps_c,lim = 3.5e-3. The damage
that the micro-seismic velocity ratio V/V0 = 1 - D records is made to grow with the loss of
secant stiffness,

    D = lambda (1 - sigma_bar / (E_ci eps)),  lambda = 0.92.

The identified effective law sigma_eff = sigma_bar / (1 - D) then has the secant modulus
E_ci s / (1 - lambda + lambda s), s = sigma_bar / (E_ci eps), which falls as s falls: it never
grows. It rises strictly over the whole range only for lambda above about 0.894 (on a grid of
2e6 strains its smallest tangent is then 5.2 GPa, at eps_c,lim); with lambda <= 0.85 it
falls past the peak. The curve's slope is E_ci only at eps = 0, so the first point is at
eps = 1e-5, where the identified E is 0.05 % below E_ci.

Run it from anywhere: ``python scenes/laws/make_synthetic_concrete.py``. The values are written
with ``repr``, so the file is the same on every run and platform.
"""

from pathlib import Path

F_CM = 38e6  # Pa, mean compressive strength
E_CI = 33.6e9  # Pa, tangent modulus at the origin
EPS_C1 = 2.3e-3  # strain at the peak
EPS_LIM = 3.5e-3  # last strain of the curve (eps_c,lim)
LAMBDA = 0.92  # D = LAMBDA (1 - sigma_bar / (E_ci eps))
FIRST = 1e-5  # first strain: the identified E is the secant up to it
STEP = 5e-5  # strain step after it

OUT = Path(__file__).resolve().parent / "synthetic_concrete.csv"


def average_stress(eps: float) -> float:
    """fib MC2010 compressive curve: the average stress (Pa) at strain ``eps``."""
    k = E_CI * EPS_C1 / F_CM
    eta = eps / EPS_C1
    return F_CM * (k * eta - eta * eta) / (1.0 + (k - 2.0) * eta)


def damage(eps: float, sigma_bar: float) -> float:
    """The synthetic micro-seismic damage D at strain ``eps``."""
    return LAMBDA * (1.0 - sigma_bar / (E_CI * eps))


def rows() -> list[tuple[float, float, float]]:
    """(strain, sigma_bar, V/V0) at FIRST, then every STEP up to EPS_LIM."""
    n = round(EPS_LIM / STEP)
    out = []
    for eps in [FIRST] + [round(i * STEP, 12) for i in range(1, n + 1)]:
        sigma = average_stress(eps)
        out.append((eps, sigma, 1.0 - damage(eps, sigma)))
    return out


def csv_text() -> str:
    """The CSV file: its comment lines, the header and the rows."""
    k = E_CI * EPS_C1 / F_CM
    lines = [
        "# SYNTHETIC data: no specimen was tested (made by make_synthetic_concrete.py).",
        "# Average curve: fib Model Code 2010 compression, sigma_bar/f_cm = (k eta - eta^2) /",
        "#   (1 + (k - 2) eta), eta = eps/eps_c1, k = E_ci eps_c1/f_cm, for a C30/37-like",
        f"#   concrete: f_cm = {F_CM!r} Pa, E_ci = {E_CI!r} Pa, eps_c1 = {EPS_C1!r}, "
        f"k = {k:.6g},",
        f"#   from eps = {FIRST!r}, then every {STEP!r}, to eps_c,lim = {EPS_LIM!r}.",
        f"# Damage: D = lambda (1 - sigma_bar/(E_ci eps)), lambda = {LAMBDA!r}; V/V0 = 1 - D.",
        "# Columns: strain (average, compression positive), sigma_bar (average stress, Pa,",
        "#   compression positive), V/V0 (micro-seismic velocity ratio).",
        "strain,sigma_bar,V/V0",
    ]
    lines += [f"{e!r},{s!r},{v!r}" for e, s, v in rows()]
    return "\n".join(lines) + "\n"


def main() -> None:
    """Write the CSV beside this script."""
    OUT.write_text(csv_text(), encoding="utf-8")
    print(f"wrote {OUT} ({len(rows())} rows)")


if __name__ == "__main__":
    main()
