"""Bonded inclusion contours (Section 2.2, the paper's conclusions): the bond judged by the
traction on its contour, interface cracks nucleating on it, a crack that meets a weaker
contour running along it (detachment), and branching when both ways are critical."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from test_cracking import strip

import decm_fast as d
from decm_fast import kernels as K
from decm_fast.contact.crack_faces import crack_pairs
from decm_fast.fracture import leon_a
from decm_fast.fracture.contours import contour_paths

SCENES = Path(__file__).parent.parent / "scenes"


def brute_distance(sigma, tau, f_t, a):
    """Signed distance of (sigma, |tau|) from the parabola sigma = f_t - s^2 / a, by a dense
    search on s refined twice around the best sample."""
    lo, hi = -4 * math.sqrt(a * (f_t + abs(sigma))) - abs(tau), \
        4 * math.sqrt(a * (f_t + abs(sigma))) + abs(tau)
    for _ in range(3):
        s = np.linspace(lo, hi, 200001)
        e = np.hypot(f_t - s * s / a - sigma, s - abs(tau))
        k = int(np.argmin(e))
        step = s[1] - s[0]
        lo, hi = s[k] - 2 * step, s[k] + 2 * step
    inside = tau * tau < a * (f_t - sigma)
    return e[k] if inside else -e[k]


def test_traction_distance_against_a_brute_force_search():
    rng = np.random.default_rng(7)
    f_t, f_c = 2e6, 25e6
    a = leon_a(f_t, f_c)
    sigma = rng.uniform(-40e6, 6e6, 300)
    tau = rng.uniform(-30e6, 30e6, 300)
    n = len(sigma)
    got = K.leon_tractions(sigma, tau, np.full(n, f_t), np.full(n, a))
    ref = np.array([brute_distance(s, t, f_t, a) for s, t in zip(sigma, tau)])
    assert np.abs(got - ref).max() < 1e-10 * f_c
    # on the sigma axis it is a Mohr circle of radius 0
    circle, _, _ = K.leon_circles(sigma, np.zeros(n), np.full(n, f_t), np.full(n, a))
    axis = K.leon_tractions(sigma, np.zeros(n), np.full(n, f_t), np.full(n, a))
    assert np.abs(axis - circle).max() < 1e-8 * f_c
    # a material that never cracks
    assert np.isinf(K.leon_tractions(sigma[:3], tau[:3], np.full(3, np.inf), np.full(3, a))).all()


def test_a_mohr_circle_is_its_most_critical_plane():
    # the circle's d is the smallest traction d over the planes of its stress state
    rng = np.random.default_rng(3)
    f_t, a = 3e6, leon_a(3e6, 30e6)
    stress = rng.uniform(-20e6, 5e6, (50, 3))
    d_circle, _, _ = K.leon_planes(stress, np.full(50, f_t), np.full(50, a))
    th = np.linspace(0, math.pi, 20001)
    nx, ny = np.cos(th), np.sin(th)
    for s, dc in zip(stress, d_circle):
        sn = s[0] * nx * nx + s[1] * ny * ny + 2 * s[2] * nx * ny
        tn = (s[1] - s[0]) * nx * ny + s[2] * (nx * nx - ny * ny)
        dp = K.leon_tractions(sn, tn, np.full(len(th), f_t), np.full(len(th), a))
        assert dp.min() == pytest.approx(dc, abs=1e-5 * 30e6)


def debond_strip(bond_f_t, inclusion_f_t=None, method="monolithic", notch=0.02):
    """The strip of the crack tests whose notch line runs head-on into a stiff round
    inclusion (R = 8 mm, contour from x = 67 mm), bonded with strength ``bond_f_t``;
    ``inclusion_f_t`` makes the inclusion crackable. The notch reaches ``notch`` (m)."""
    scene = strip("hoop", method=method, nucleation=False, notch=notch)
    stiff = d.Material(E=3e11, nu=0.2, f_t=inclusion_f_t,
                       f_c=None if inclusion_f_t is None else 10 * inclusion_f_t)
    inc = d.Inclusion(shape="circle", center=(0.025, 0.1 - 0.2 / 3), radius=0.008,
                      material="stiff", elements=[(1, 1)], bond=d.Bond(f_t=bond_f_t))
    return dataclasses.replace(scene, inclusions=(inc,),
                               materials={**scene.materials, "stiff": stiff},
                               mesh=d.MeshOptions(size=0.01, inclusion_size=0.002))


def on_contour(path, points, tol=1e-9):
    return path.distance(np.asarray(points))[0] <= tol


def test_a_crack_meeting_a_weak_bond_head_on_detaches_the_inclusion_both_ways():
    # the notch ends 2 mm before the contour, so the first increment meets it head-on
    # (kink -0.4 deg: 0.01 mm off the vertex, which it snaps to within 0.25 mm). From the
    # notch at 20 mm the path wandered by 0.4 mm over 47 mm on some CPUs (kinks of +-0.2
    # deg, growing near the stiff inclusion) and met the contour off its axis: one way only
    res = d.solve(debond_strip(0.5e6, notch=0.065))
    (path,) = contour_paths(res.scene)
    (crack,) = res.run.cracks.cracks
    first, second = crack.branches
    arrival = np.array([0.067, 0.1])
    # the notch's tip reached the contour where the notch line meets it, and branched there
    # (both ways along the contour critical together): the new branch starts at that point
    assert second.points[1] == pytest.approx(arrival, abs=1e-6)
    assert any(np.abs(p - arrival).max() < 1e-6 for p in first.points)
    for br in (first, second):
        # each branch runs along the contour from the arrival point, its vertices the
        # contour's own (its faces are the contour's segments)
        k = next(i for i, p in enumerate(br.points) if np.abs(p - arrival).max() < 1e-6)
        along = on_contour(path, br.points[k:k + 3])
        assert along.all()
    # one way round the inclusion, then out into the matrix across the load, to the side
    grown = max((first, second), key=lambda b: len(b.points))
    assert grown.stopped == "boundary" and grown.tip[0] == pytest.approx(0.1)
    off = ~on_contour(path, grown.points)
    assert off[-1] and abs(grown.tip[1] - 0.1) > 0.004  # it left above or below the inclusion
    # every crack vertex outside the inclusion: none crossed it
    r = np.hypot(*(np.concatenate([first.path(), second.path()]) - [0.075, 0.1]).T)
    assert r.min() >= 0.008 * math.cos(math.pi / len(path.points)) - 1e-9
    # the faces along the contour are split and none overlaps, where three faces meet too:
    # there each of the three pairs of copies has its own frame, and none is left out
    faces = res.run.cracks.faces
    _, _, in_contact = crack_pairs(faces, 0.6, res.model.fixed)
    assert in_contact.all()
    junction = np.flatnonzero(np.abs(faces.points - arrival).max(axis=1) < 1e-6)
    assert len(junction) == 3  # one pair across each face meeting at the branching point
    assert len(np.unique(np.concatenate([faces.a[junction], faces.b[junction]]))) == 3
    opening = faces.opening(res.u)
    assert len(opening) and opening.min() > -1e-6 * np.abs(res.u).max()


def test_a_strong_bond_lets_the_crack_cross_a_crackable_inclusion():
    # the same strip, the inclusion as strong as the matrix, its contour far stronger
    res = d.solve(debond_strip(30e6, inclusion_f_t=3e6))
    (path,) = contour_paths(res.scene)
    pts = np.concatenate([b.path() for c in res.run.cracks.cracks for b in c.branches])
    r = np.hypot(*(pts - [0.075, 0.1]).T)
    assert (r < 0.006).any()  # through the inclusion's inside
    assert on_contour(path, pts).sum() <= 2  # at most where it crosses the contour


def test_interface_cracks_nucleate_above_and_below_a_stiff_inclusion():
    # the shipped scene: the bond fails first where the contour's normal stress peaks
    scene = d.load_scene(SCENES / "crack_inclusion_debond.toml")
    res = d.solve(scene)
    cr = res.run.cracks
    (path,) = contour_paths(scene)
    centre = np.array([0.075, 0.075])
    R, h = 0.012, scene.mesh.inclusion_size
    assert [c.origin for c in cr.cracks] == ["nucleation", "nucleation"]
    for c in cr.cracks:
        rel = c.seed.mean(axis=0) - centre
        assert abs(rel[0]) < h and abs(abs(rel[1]) - R) < h  # a pole, across the load
        assert len(c.branches) == 2
        for br in c.branches:  # both ways along the contour, and only along it
            assert on_contour(path, br.points).all() and len(br.points) > 2
    assert {np.sign(c.seed.mean(axis=0)[1] - centre[1]) for c in cr.cracks} == {-1.0, 1.0}
    # decm-fast (the scene's method) and monolithic grow the same cracks
    ref = d.solve(scene.with_solver(method="monolithic"))
    got = [p for c in cr.cracks for p in (b.path() for b in c.branches)]
    want = [p for c in ref.run.cracks.cracks for p in (b.path() for b in c.branches)]
    assert len(got) == len(want)
    assert all(g.shape == w.shape and np.abs(g - w).max() < 1e-9 for g, w in zip(got, want))
