"""Leon's domain in the Mohr plane: signed distances against a direct search on the parabola,
the vertex and tangency regimes, the uniaxial circles, crack planes and the nucleation scan."""

import math

import numpy as np
import pytest
from conftest import in_numba_threads

from decm_fast import kernels as K
from decm_fast.fracture import NEVER_CRACKS, LeonDomain, MohrPlanes, leon_a, scan

# (f_t, f_c): concrete-like in MPa, in Pa, and f_c < 3 f_t (tension circle past the vertex)
STRENGTHS = [(3.0, 30.0), (1.0, 10.0), (2.65, 40.0), (3.0e6, 30.0e6), (5.0, 12.0)]


def brute_distance(C, R, f_t, a):
    """Signed distance of Mohr circles from ``tau^2 = a (f_t - sigma)`` by direct search.

    A grid over ``tau >= 0`` (the parabola is symmetric) up to ``|f_t - C| + a`` (the nearest
    point is no farther than the vertex), then golden section on the bracketing cells; the
    squared distance is unimodal in ``tau >= 0``. Returns ``(d, tau)`` of the nearest point.
    """
    C, R, f_t, a = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (C, R, f_t, a)))

    def dist2(tau):
        return (f_t - tau * tau / a - C) ** 2 + tau * tau

    grid = np.linspace(0.0, 1.0, 4001)
    T = np.abs(f_t - C) + a
    taus = T[:, None] * grid[None, :]
    k = np.argmin((f_t[:, None] - taus**2 / a[:, None] - C[:, None]) ** 2 + taus**2, axis=1)
    rows = np.arange(len(C))
    lo = taus[rows, np.maximum(k - 1, 0)]
    hi = taus[rows, np.minimum(k + 1, len(grid) - 1)]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = dist2(x1), dist2(x2)
    for _ in range(200):
        left = f1 < f2
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        f1, f2 = dist2(x1), dist2(x2)
    cand = np.stack([lo, hi, x1, x2, np.zeros_like(lo)])
    vals = dist2(cand)
    best = np.argmin(vals, axis=0)
    dist = np.sqrt(vals[best, rows])
    inside = C <= f_t  # the centre lies in the domain: a positive distance
    return np.where(inside, dist, -dist) - R, cand[best, rows]


def random_circles(rng, n, f_t, f_c):
    C = rng.uniform(-2.0 * f_c, 2.0 * f_t, n)
    R = rng.uniform(0.0, f_c, n)
    return C, R


def random_stress(rng, n, scale):
    return np.ascontiguousarray(rng.normal(0.0, scale, (n, 3)))


def rotate(stress, phi):
    """The stress tensors rotated by ``phi``: ``Q S Q^T``."""
    c, s = math.cos(phi), math.sin(phi)
    Q = np.array([[c, -s], [s, c]])
    S = np.stack([np.stack([stress[:, 0], stress[:, 2]], -1),
                  np.stack([stress[:, 2], stress[:, 1]], -1)], -2)
    Sr = Q @ S @ Q.T
    return np.ascontiguousarray(np.stack([Sr[:, 0, 0], Sr[:, 1, 1], Sr[:, 0, 1]], -1))


def traction(stress, angle):
    """Normal stress and |shear stress| on the plane of normal ``(cos angle, sin angle)``."""
    nx, ny = np.cos(angle), np.sin(angle)
    tx = stress[:, 0] * nx + stress[:, 2] * ny
    ty = stress[:, 2] * nx + stress[:, 1] * ny
    sn = tx * nx + ty * ny
    return sn, np.abs(-tx * ny + ty * nx)


def mohr(stress):
    C = 0.5 * (stress[:, 0] + stress[:, 1])
    R = np.hypot(0.5 * (stress[:, 0] - stress[:, 1]), stress[:, 2])
    return C, R


# ---------------------------------------------------------------------------------------------
# Leon's parabola and the signed distance
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("f_t", "f_c"), STRENGTHS)
def test_leon_a_both_forms(f_t, f_c):
    a = leon_a(f_t, f_c)
    assert a == pytest.approx((math.sqrt(f_c + f_t) - math.sqrt(f_t)) ** 2, rel=1e-14)
    assert a == pytest.approx((2 * f_t + f_c) - 2 * math.sqrt(f_t * (f_t + f_c)), rel=1e-13)


def test_distance_against_direct_search():
    rng = np.random.default_rng(7)
    C, R, ft, a = [], [], [], []
    for f_t, f_c in STRENGTHS:
        c, r = random_circles(rng, 400, f_t, f_c)
        C.append(c)
        R.append(r)
        ft.append(np.full(c.size, f_t))
        a.append(np.full(c.size, leon_a(f_t, f_c)))
    C, R, ft, a = (np.concatenate(x) for x in (C, R, ft, a))
    d, s_star, tau_star = K.leon_circles(C, R, ft, a)
    ref, tau_ref = brute_distance(C, R, ft, a)
    scale = np.maximum.reduce([np.abs(C), R, ft + a])
    assert np.all(np.abs(d - ref) <= 1e-10 * scale)
    # the nearest point too, at the precision a direct search has on a flat minimum
    assert np.all(np.abs(tau_star - tau_ref) <= 1e-6 * scale)
    assert np.all(tau_star >= 0)
    vertex = C >= ft - a / 2
    assert vertex.sum() > 300 and (~vertex).sum() > 300, "both regimes are exercised"
    assert np.all(s_star[~vertex] == C[~vertex] + a[~vertex] / 2)
    assert np.all(tau_star[~vertex] > 0)
    # per-circle domains in one call equal one domain at a time
    for f_t, f_c in STRENGTHS:
        sel = ft == f_t
        assert np.array_equal(LeonDomain(f_t, f_c).distance(C[sel], R[sel]), d[sel])


@pytest.mark.parametrize(("f_t", "f_c"), STRENGTHS)
def test_vertex_regime_is_exact(f_t, f_c):
    rng = np.random.default_rng(3)
    a = leon_a(f_t, f_c)
    C = np.concatenate([[f_t - a / 2, f_t, f_t + f_c], rng.uniform(f_t - a / 2, f_t + f_c, 500)])
    R = rng.uniform(0.0, f_c, C.size)
    d, s_star, tau_star = K.leon_circles(C, R, np.full(C.size, f_t), np.full(C.size, a))
    assert np.array_equal(d, f_t - C - R)
    assert np.all(s_star == f_t) and np.all(tau_star == 0)


def test_example_of_the_notes():
    dom = LeonDomain(3.0, 30.0)
    assert dom.a == pytest.approx(16.10, abs=0.005)
    assert dom.cohesion == pytest.approx(6.95, abs=0.005)
    boundary = dom.f_t - dom.a / 2
    assert boundary == pytest.approx(-5.05, abs=0.005)
    # vertex down to the boundary, tangency just below it, with d continuous across
    C = np.array([boundary, np.nextafter(boundary, -np.inf), boundary - 1e-9])
    R = np.full(3, 4.0)
    d, s_star, tau_star = K.leon_circles(C, R, np.full(3, dom.f_t), np.full(3, dom.a))
    assert d[0] == dom.f_t - boundary - 4.0 and s_star[0] == dom.f_t and tau_star[0] == 0
    assert np.all(tau_star[2:] > 0)
    assert np.all(np.abs(d - (dom.f_t - C - R)) <= 1e-12 * 30.0)


@pytest.mark.parametrize(("f_t", "f_c"), STRENGTHS[:4])
def test_uniaxial_circles_touch(f_t, f_c):
    dom = LeonDomain(f_t, f_c)
    C = np.array([f_t / 2, -f_c / 2])
    R = np.array([f_t / 2, f_c / 2])
    d, s_star, tau_star = K.leon_circles(C, R, np.full(2, f_t), np.full(2, dom.a))
    assert np.all(np.abs(d) <= 1e-12 * f_c)
    assert s_star[0] == f_t and tau_star[0] == 0  # tension: at the vertex
    # compression: the tangency sits at sigma = -cohesion, tau = sqrt(a (f_t + cohesion))
    assert s_star[1] == pytest.approx(-dom.cohesion, rel=1e-12)
    assert tau_star[1] == pytest.approx(math.sqrt(dom.a * (f_t + dom.cohesion)), rel=1e-12)


def test_tension_circle_crosses_when_f_c_below_3_f_t():
    # the vertex's radius of curvature a/2 is then below the circle's radius f_t/2
    f_t, f_c = 5.0, 12.0
    assert LeonDomain(f_t, f_c).a < f_t
    assert LeonDomain(f_t, f_c).distance(f_t / 2, f_t / 2) < -1e-3 * f_t
    assert abs(LeonDomain(f_t, f_c).distance(-f_c / 2, f_c / 2)) <= 1e-12 * f_c


def test_uniaxial_compression_plane_of_the_notes():
    dom = LeonDomain(3.0, 30.0)
    # (stress, load axis, sigma_1 direction): compression along y, then along x
    cases = (([0.0, -30.0, 0.0], math.pi / 2, 0.0), ([-30.0, 0.0, 0.0], 0.0, math.pi / 2))
    for stress, load_axis, theta1 in cases:
        p = dom.planes(np.array([stress]))
        assert isinstance(p, MohrPlanes)
        assert abs(p.d[0]) <= 1e-12 * 30.0
        assert p.theta1[0] == pytest.approx(theta1, abs=1e-15)
        for sign in (1.0, -1.0):
            normal = p.theta1[0] + sign * p.alpha[0]
            crack = normal + math.pi / 2
            to_axis = abs((crack - load_axis + math.pi / 2) % math.pi - math.pi / 2)
            assert math.degrees(to_axis) == pytest.approx(28.8, abs=0.05)
            sn, tn = traction(np.array([stress]), normal)
            assert sn[0] == pytest.approx(-6.95, abs=0.005)
            assert tn[0] == pytest.approx(12.66, abs=0.005)


def test_domain_rejects_bad_strengths():
    for f_t, f_c in ((0.0, 30.0), (-1.0, 30.0), (3.0, math.inf), (math.nan, 30.0)):
        with pytest.raises(ValueError):
            LeonDomain(f_t, f_c)
    with pytest.raises(ValueError, match="R"):
        LeonDomain(3.0, 30.0).distance([0.0], [-1.0])
    assert LeonDomain(3.0, 30.0).distance(np.zeros((2, 3)), 1.0).shape == (2, 3)


# ---------------------------------------------------------------------------------------------
# Crack planes
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("f_t", "f_c"), STRENGTHS)
def test_vertex_planes_are_normal_to_sigma_1(f_t, f_c):
    rng = np.random.default_rng(11)
    dom = LeonDomain(f_t, f_c)
    s = random_stress(rng, 4000, f_c)
    C, R = mohr(s)
    s = s[(C >= f_t - dom.a / 2) & (R > 1e-3 * f_c)]
    assert len(s) > 100
    p = dom.planes(s)
    assert np.all(p.alpha == 0)
    S = np.stack([np.stack([s[:, 0], s[:, 2]], -1), np.stack([s[:, 2], s[:, 1]], -1)], -2)
    _, vec = np.linalg.eigh(S)
    v1 = vec[:, :, 1]  # eigenvector of the larger eigenvalue, sigma_1
    cross = v1[:, 0] * np.sin(p.theta1) - v1[:, 1] * np.cos(p.theta1)
    assert np.all(np.abs(cross) <= 1e-10)
    assert np.all((p.theta1 > -math.pi / 2) & (p.theta1 <= math.pi / 2))


@pytest.mark.parametrize(("f_t", "f_c"), STRENGTHS)
def test_tangency_planes_carry_the_nearest_circle_point(f_t, f_c):
    # the traction on either candidate plane is the circle point on the ray from the centre
    # to the tangency point, so it lies |d| from that point
    rng = np.random.default_rng(5)
    dom = LeonDomain(f_t, f_c)
    s = random_stress(rng, 4000, f_c)
    s[:, :2] -= f_c  # mostly compressive: the tangency regime
    C, R = mohr(s)
    tangency = C < f_t - dom.a / 2
    s, C, R = s[tangency], C[tangency], R[tangency]
    assert len(s) > 100
    p = dom.planes(s)
    d, s_star, tau_star = K.leon_circles(C, R, np.full(C.size, f_t), np.full(C.size, dom.a))
    assert np.all(np.abs(p.d - d) <= 1e-13 * f_c)
    assert np.all((p.alpha > 0) & (p.alpha < math.pi / 4))
    for sign in (1.0, -1.0):
        sn, tn = traction(s, p.theta1 + sign * p.alpha)
        assert np.all(np.abs((sn - C) * tau_star - tn * dom.a / 2) <= 1e-10 * f_c * (R + f_c))
        assert np.all(sn - C >= -1e-12 * f_c)
        assert np.all(np.abs(np.hypot(sn - s_star, tn - tau_star) - np.abs(d)) <= 1e-10 * f_c)


@pytest.mark.parametrize(("f_t", "f_c"), STRENGTHS[:3])
def test_planes_rotate_with_the_stress(f_t, f_c):
    rng = np.random.default_rng(2)
    dom = LeonDomain(f_t, f_c)
    s = random_stress(rng, 2000, f_c)
    s[: len(s) // 2, :2] -= f_c
    C, R = mohr(s)
    # away from hydrostatic states (no sigma_1 direction) and from the regime boundary,
    # where alpha grows like a square root
    s = s[(R > 1e-3 * f_c) & (np.abs(C - (f_t - dom.a / 2)) > 1e-6 * f_c)]
    p = dom.planes(s)
    for phi in rng.uniform(-math.pi, math.pi, 5):
        q = dom.planes(rotate(s, phi))
        shift = (q.theta1 - p.theta1 - phi + math.pi / 2) % math.pi - math.pi / 2
        assert np.all(np.abs(shift) <= 1e-9)
        assert np.all(np.abs(q.d - p.d) <= 1e-12 * f_c * 10)
        assert np.all(np.abs(q.alpha - p.alpha) <= 1e-9)


# ---------------------------------------------------------------------------------------------
# The nucleation scan
# ---------------------------------------------------------------------------------------------


def scan_case(rng, M):
    """Random triangle stresses, two materials: concrete-like, and one that never cracks."""
    stress = random_stress(rng, M, 10.0)
    material = rng.integers(0, 2, M)
    concrete = LeonDomain(3.0, 30.0)
    f_t = np.array([concrete.f_t, NEVER_CRACKS])
    a = np.array([concrete.a, np.nan])  # ignored where the material never cracks
    return stress, material, f_t, a


def test_scan_equals_planes_per_triangle():
    stress, material, f_t, a = scan_case(np.random.default_rng(0), 20000)
    d = scan(stress, material, f_t, a)
    ref = K.leon_planes(stress, f_t[material], a[material])[0]
    assert np.array_equal(d, ref)
    assert np.all(d[material == 1] == np.inf)
    assert np.all(np.isfinite(d[material == 0]))
    assert (d < 0).any() and (d[material == 0] > 0).any()
    assert np.array_equal(d, K.scan_triangles(stress, material, f_t, a))
    assert scan(np.zeros((0, 3)), np.zeros(0, dtype=np.int64), f_t, a).shape == (0,)


@pytest.mark.parametrize(("args", "match"), [
    ({"material": np.array([0, 2])}, "material"),
    ({"material": np.array([0, -1])}, "material"),
    ({"material": np.array([0.0, 1.0])}, "material"),
    ({"f_t_table": np.array([3.0, 0.0])}, "f_t_table"),
    ({"f_t_table": np.array([3.0, np.nan])}, "f_t_table"),
    ({"a_table": np.array([np.nan, 1.0])}, "a_table"),
    ({"a_table": np.array([1.0])}, "a_table"),
    ({"stress": np.zeros((2, 2))}, "stress"),
])
def test_scan_rejects_bad_input(args, match):
    kw = {"stress": np.zeros((2, 3)), "material": np.array([0, 1]),
          "f_t_table": np.array([3.0, NEVER_CRACKS]), "a_table": np.array([16.1, np.nan])}
    kw.update(args)
    with pytest.raises(ValueError, match=match):
        scan(**kw)


def test_fracture_kernels_identical_for_one_and_two_threads(tmp_path):
    code = """
    from test_leon import scan_case
    from decm_fast import kernels as K
    from decm_fast.fracture import scan
    stress, material, f_t, a = scan_case(np.random.default_rng(4), 100003)
    out["scan"] = scan(stress, material, f_t, a)
    ft, aa = np.full(len(stress), 3.0), np.full(len(stress), 16.1)
    out["d"], out["theta1"], out["alpha"] = K.leon_planes(stress, ft, aa)
    # a few states (a tip's vertices) are judged in the calling thread: the same values
    few = K.leon_planes(np.ascontiguousarray(stress[:12]), ft[:12], aa[:12])
    out["few"] = np.array([np.array_equal(x, y[:12]) for x, y in
                           zip(few, (out["d"], out["theta1"], out["alpha"]))])
    C = np.ascontiguousarray(stress[:, 0])
    R = np.abs(stress[:, 1])
    out["c_d"], out["s_star"], out["tau_star"] = K.leon_circles(C, R, ft, aa)
    """
    one, two = (in_numba_threads(code, n, tmp_path) for n in (1, 2))
    for key in one:
        assert np.array_equal(one[key], two[key]), key
    assert one["few"].all()
