"""The nucleation scan over the triangles (pytest-benchmark; not part of ``tests/``).

``decm_fast.fracture.scan`` (the parallel ``scan_triangles`` kernel behind its wrapper) against
the same signed distance from Leon's domain written with NumPy array operations, on random
stresses in two materials, one of which never cracks. The times are reported, not asserted.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from decm_fast.fracture import NEVER_CRACKS, leon_a, scan

SIZES = (10**5, 10**6)


def case(M: int, seed: int = 0):
    """Random triangle stresses (MPa), a concrete-like material and one that never cracks."""
    rng = np.random.default_rng(seed)
    stress = rng.normal(0.0, 10.0, (M, 3))
    material = rng.integers(0, 2, M)
    f_t = np.array([3.0, NEVER_CRACKS])
    a = np.array([leon_a(3.0, 30.0), np.nan])
    return stress, material, f_t, a


def numpy_scan(stress, material, f_t_table, a_table):
    """The reference: vertex and tangency regimes evaluated on whole arrays."""
    f_t, a = f_t_table[material], a_table[material]
    C = 0.5 * (stress[:, 0] + stress[:, 1])
    R = np.hypot(0.5 * (stress[:, 0] - stress[:, 1]), stress[:, 2])
    h = 0.5 * a
    with np.errstate(invalid="ignore"):  # inf - inf for the material that never cracks
        tau = np.sqrt(a * np.maximum(0.0, (f_t - C) - h))
        d = np.where(C >= f_t - h, (f_t - C) - R, np.hypot(h, tau) - R)
    d[~np.isfinite(f_t)] = np.inf
    return d


@pytest.fixture(scope="module", autouse=True)
def warm():
    """Load the compiled kernel and start Numba's thread pool before anything is timed."""
    scan(*case(1000))


@pytest.mark.parametrize("method", ["scan", "numpy"])
@pytest.mark.parametrize("M", SIZES, ids=lambda M: f"{M:.0e}")
def test_scan_triangles(benchmark, M, method):
    args = case(M)
    fn = scan if method == "scan" else numpy_scan
    d = benchmark.pedantic(fn, args=args, rounds=20, iterations=1, warmup_rounds=1)
    benchmark.extra_info.update({"kind": "fracture_scan", "triangles": M, "method": method,
                                 "numba_threads": numba.get_num_threads()})
    ref = scan(*args) if method == "numpy" else numpy_scan(*args)
    np.testing.assert_allclose(d, ref, rtol=1e-13, atol=1e-13 * 30.0)
