"""The crack criterion at a tip (Section 2.2): Mohr circles on the tip polygon, Leon's domain.

A regular polygon of radius r is centred on the tip, one vertex straight ahead. At each
vertex the Mohr circle of the stress of the triangle holding it (in whichever discrete
element that is) is measured against Leon's domain by its signed distance d. The critical
circle is the one with the most negative d, and the tip extends when d < 0.

Three rules give the direction:

- ``pole`` (the paper's): the line from the Mohr pole to the tangency point of the critical
  circle, i.e. the plane whose traction is the point of the circle nearest the parabola.
  In the vertex regime that plane is normal to sigma_1; otherwise there are two mirror
  planes, at +-alpha from it. Of the two, the tip takes the one that points nearer the
  critical vertex: the crack runs into the material whose circle is critical, which is
  how we read the paper's "constraint conditions".
- ``traction`` (the default with cohesive faces): the maximum tangential stress criterion
  with the mode mixity of the traction ahead. The stress is averaged round the tip (each
  triangle within ``AVERAGE_REACH`` r weighted by its area and a Gaussian of its distance,
  standard deviation r, as Wells and Sluys (2001) average it), and its traction on the
  plane the crack would continue on, normal ``t_n`` and shear ``t_s``, stands for
  (K_I, K_II): the kink is ``2 atan((t_n - sqrt(t_n^2 + 8 t_s^2)) / (4 t_s))``, the MTS
  angle. A cohesive tip's field is smooth: on the line ahead of a mode I process zone the
  stress along the crack equals the stress across it plus the T-stress (Westergaard), and
  a deep-notched beam's T-stress is positive, so sigma_1 there is the stress *along* the
  crack; every rule that follows the largest stress (the pole rule, the hoop stress's
  peak, the normal to sigma_1, and the principal plane nearer the heading, which near
  equal principal stresses follows their round-off) turned Petersson's beam sideways. The
  traction on the continuation plane does not see the stress along the crack, as MTS does
  not see T: a mode I tip (t_s = 0) goes straight.
- ``hoop``: the generalised maximum tangential stress on the same circle: the hoop stress
  sampled along it, fitted with the first five terms of Williams' expansion, and the fit's
  maximum ahead of the faces. Where the circle meets a second material the expansion does
  not hold, and where no hoop stress is tensile there is no maximum to follow: there the
  pole rule decides.

The pole rule's vertices are 360/n degrees apart, and the critical one can pass from a vertex
to the next with a small change of the field: the directions of the vertices critical
together are averaged, with weights that fall from 1 (the smallest d) to 0 (d larger by
``TIE`` of the critical radius). That also breaks the mode I tie (two mirror maxima at +-60
degrees) symmetrically.

The vertex straight behind the tip lies on the crack faces and is skipped, as are vertices
outside the material (beyond the domain, in holes) and in materials that never crack.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import kernels as K

TIE = 0.05  # d within 5% of the critical circle's radius: critical together
HOOP_SAMPLES = 16  # hoop-stress samples per polygon side
BRANCH_SHARE = 1 / 3  # the least weight each of two planes needs for the tip to branch
AVERAGE_REACH = 2.0  # tip radii: the disc the traction rule averages the stress over
READ_AT = (0.25, 0.5, 1.0)  # where the traction rule reads its onset, in reaches


@dataclass(frozen=True)
class TipCheck:
    """The criterion at one tip: the smallest signed distance ``d`` (Pa) of the polygon's
    Mohr circles to Leon's domain, the radius ``R`` of that circle, the polygon vertices
    critical together, the direction (rad, from the x axis) the rule gives, and its
    deviation from the tip's current direction (rad, counter-clockwise positive)."""

    d: float
    R: float
    critical: tuple
    direction: float
    kink: float
    vertices: np.ndarray  # (n, 2) the polygon
    vertex_d: np.ndarray  # (n,) d at each vertex (inf where skipped)
    # on a bonded contour: the senses (+1 counter-clockwise, -1 clockwise) in which the tip
    # runs along it, two when both are critical together (the tip branches); () off it
    follows: tuple = ()
    # a bifurcation: the direction (rad, from the x axis) of a second branch, None without
    fork: float | None = None


# vertex_stress -> (the reading of the onset, the reading of the direction). The onset is a
# strength check at r, whose toughness (g of the notes, derived for the stress at r itself)
# the triangle's stress keeps: the nodal mean smooths the peak and starts a notched beam 2%
# later. The direction is the pole construction on the critical circle, which the nodal
# reading makes four times less dependent on the mesh (see the README's measurements).
READINGS = {"triangle": ("triangle", "triangle"), "nodal": ("nodal", "nodal"),
            "split": ("triangle", "nodal")}


def locate(q: np.ndarray, points: np.ndarray, triangles: np.ndarray,
           candidates: np.ndarray) -> np.ndarray:
    """The triangle (among ``candidates``) holding each point of ``q``, -1 where none does;
    barycentric coordinates of each point in each candidate, the first that holds it."""
    p = points[triangles[candidates]]  # (c, 3, 2)
    v0, v1 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    det = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
    w = q[:, None, :] - p[None, :, 0, :]  # (q, c, 2)
    l1 = (w[..., 0] * v1[None, :, 1] - w[..., 1] * v1[None, :, 0]) / det[None, :]
    l2 = (v0[None, :, 0] * w[..., 1] - v0[None, :, 1] * w[..., 0]) / det[None, :]
    eps = 1e-12
    inside = (l1 >= -eps) & (l2 >= -eps) & (l1 + l2 <= 1 + eps)
    found = inside.any(axis=1)
    first = inside.argmax(axis=1)
    return np.where(found, candidates[first], -1)


def near_triangles(center: np.ndarray, radius: float, points: np.ndarray,
                   triangles: np.ndarray, candidates: np.ndarray | None = None) -> np.ndarray:
    """The triangles (of ``candidates``, default all) whose bounding box meets the square of
    half-side ``radius``."""
    cand = np.arange(len(triangles)) if candidates is None else candidates
    p = points[triangles[cand]]
    lo, hi = p.min(axis=1), p.max(axis=1)
    return cand[((hi >= center - radius) & (lo <= center + radius)).all(axis=1)]


def vertex_stress(q: np.ndarray, tri: np.ndarray, points: np.ndarray, triangles: np.ndarray,
                  stress: np.ndarray, material: np.ndarray, cand: np.ndarray) -> np.ndarray:
    """The stress at the points ``q`` (k, 2) inside the triangles ``tri``: interpolated
    linearly from the nodal stresses of each triangle's nodes, a nodal stress being the
    area-weighted mean of the stresses of the triangles (of ``cand``) of the same material
    around the node, as the Cell Method's dual cells average it. The crack faces' node
    copies keep the two faces apart, and a contour keeps the materials apart."""
    T = triangles[cand]
    p = points[T]
    area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    nodes, local = np.unique(T, return_inverse=True)
    local = local.reshape(T.shape)
    mats = np.unique(material[tri])
    nodal = np.zeros((len(mats), len(nodes), 3))
    for m, mat in enumerate(mats):  # the one or two materials at the polygon
        w = np.where(material[cand] == mat, area, 0.0)
        wsum = np.bincount(local.ravel(), np.repeat(w, 3), len(nodes))
        for c in range(3):
            nodal[m, :, c] = np.bincount(local.ravel(), np.repeat(w * stress[cand, c], 3),
                                         len(nodes)) / np.maximum(wsum, 1e-300)
    vt = points[triangles[tri]]  # (k, 3, 2)
    e1, e2 = vt[:, 1] - vt[:, 0], vt[:, 2] - vt[:, 0]
    r = q - vt[:, 0]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    l1 = (r[:, 0] * e2[:, 1] - r[:, 1] * e2[:, 0]) / det
    l2 = (e1[:, 0] * r[:, 1] - e1[:, 1] * r[:, 0]) / det
    lam = np.column_stack([1 - l1 - l2, l1, l2])
    m = np.searchsorted(mats, material[tri])
    at = np.searchsorted(nodes, triangles[tri])  # (k, 3): the nodes are among cand's
    return (lam[:, :, None] * nodal[m[:, None], at]).sum(axis=1)


def wrap_angle(angle):
    """An angle brought to (-pi, pi]."""
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi


def _line(angle):
    """A line's direction brought to (-pi/2, pi/2]."""
    return (np.asarray(angle) + math.pi / 2) % math.pi - math.pi / 2


def check_tip(tip: np.ndarray, heading: float, radius: float, sides: int, rule: str,
              points: np.ndarray, triangles: np.ndarray, stress: np.ndarray,
              material: np.ndarray, f_t: np.ndarray, a: np.ndarray,
              candidates: np.ndarray | None = None, vertex: str = "triangle",
              front: bool = False, reach: float | None = None) -> TipCheck:
    """The criterion at the tip ``tip`` growing along ``heading`` (rad), from the triangle
    stresses ``stress`` (M, 3) of the mesh (``points``, ``triangles``), the triangles'
    ``material`` and the strength tables ``f_t``, ``a`` per material (``f_t = inf``: never
    cracks). ``candidates`` narrows the search for the polygon's triangles (those of the
    discrete elements near the tip, say). ``vertex``: the stress at a vertex, the
    triangle's (``"triangle"``) or interpolated from nodal stresses (``"nodal"``,
    :func:`vertex_stress`), or the triangle's for the onset and the nodal one for the
    direction (``"split"``, :data:`READINGS`). ``d``, ``R`` and ``vertex_d`` are the onset
    reading's; the direction, the fork and the vertices critical together the direction
    reading's. ``front``: only the vertices ahead of the tip (within 90 deg of the
    heading) are read, as at a cohesive tip, whose faces just behind carry f_t. ``reach``
    (m): how far ahead the traction rule's onset reads the stress (default ``radius``)."""
    phi = heading + 2 * math.pi * np.arange(sides) / sides
    verts = tip[None, :] + radius * np.column_stack([np.cos(phi), np.sin(phi)])
    cand = near_triangles(tip, 1.01 * radius, points, triangles, candidates)
    tri = locate(verts, points, triangles, cand)
    behind = np.abs(wrap_angle(phi - heading - math.pi)) < 1e-9
    use = (tri >= 0) & ~behind
    if front:
        use &= np.abs(wrap_angle(phi - heading)) <= 0.5 * math.pi + 1e-9
    onset_reading, direction_reading = READINGS[vertex]
    circles = {}
    for reading in {onset_reading, direction_reading}:
        d = np.full(sides, np.inf)
        theta1, alpha, R = np.zeros(sides), np.zeros(sides), np.zeros(sides)
        if use.any():
            t = tri[use]
            s = np.ascontiguousarray(stress[t] if reading == "triangle" else vertex_stress(
                verts[use], t, points, triangles, stress, material, cand))
            mat = material[t]
            dv, th, al = K.leon_planes(s, np.ascontiguousarray(f_t[mat]),
                                       np.ascontiguousarray(a[mat]))
            d[use], theta1[use], alpha[use] = dv, th, al
            R[use] = np.hypot(0.5 * (s[:, 0] - s[:, 1]), s[:, 2])
        circles[reading] = (d, theta1, alpha, R)
    d, _, _, R = circles[onset_reading]
    if not np.isfinite(d).any():
        return TipCheck(math.inf, 0.0, (), heading, 0.0, verts, d)
    k0 = int(np.argmin(d))
    dd, theta1, alpha, Rd = circles[direction_reading]
    j0 = int(np.argmin(dd))
    tie = np.flatnonzero(dd <= dd[j0] + TIE * max(Rd[j0], 1e-300))
    kink = _hoop_kink(tip, heading, radius, sides, points, triangles, cand, stress,
                      material) if rule == "hoop" else None
    if rule == "traction":
        kink = _traction_kink(tip, heading, radius, points, triangles, stress, material,
                              candidates)
        # the onset: the traction across the plane straight ahead, which the process zone
        # would open next (across the kinked plane it would read the stress along a crack
        # whose ligament is compressed: 2 MPa at the top of Petersson's beam's). A plane
        # closed on average within ``reach`` arrests the tip (a closed plane has no opening
        # to grow by; without it tips near the compressed top turned back); else the tip
        # grows where the stress just ahead reaches the strength. Both within ``reach``,
        # not over the direction's disc: averaged over 2 r the compressed top of a bent
        # beam's ligament arrested a tip whose material ahead was past f_t (r = 20 mm:
        # Petersson's tail 36% above r = 5 mm's)
        e = radius if reach is None else reach
        ahead = _traction_ahead(tip, heading, e, points, triangles, stress, material,
                                candidates)
        if ahead is not None and not ahead[0] > 0.0:
            margin = float(f_t[ahead[2]] - ahead[0])
        else:
            margin = _margin_ahead(tip, heading, e, points, triangles, stress, material,
                                   f_t, cand)
        if margin is not None:
            return TipCheck(margin, float(R[k0]), (), float(wrap_angle(heading + kink)),
                            float(kink), verts, d)
    fork = None
    if kink is None:
        kink, fork = _pole_kink(j0, sides, dd, theta1, alpha, Rd, phi, heading)
    return TipCheck(float(d[k0]), float(R[k0]), tuple(int(k) for k in tie),
                    float(wrap_angle(heading + kink)), float(kink), verts, d,
                    fork=None if fork is None else float(wrap_angle(heading + fork)))


def _pole_kink(k0, sides, d, theta1, alpha, R, phi, heading) -> tuple:
    """The pole rule's direction (rad, from the heading), and a second one where both
    tangency planes are critical (a bifurcation; else None).

    The direction is the mean of the directions at the vertices critical together, weighted
    from 1 (the smallest d) down to 0 (d larger by ``TIE`` of the critical circle's
    radius). It then follows the field continuously as the critical circle passes from one
    vertex to the next, and a mode I tip, whose two mirror maxima differ only by the mesh's
    scatter, goes straight (in the vertex regime each vertex has one plane).

    In the tangency regime each vertex has two mirror planes and takes the one nearer it.
    When the vertices critical together take both planes, each carrying at least
    ``BRANCH_SHARE`` of the weight, and the two mean directions lie more than a vertex
    spacing apart, both planes are critical: the heavier (the counter-clockwise one on a
    tie) is the direction, the other the fork."""
    ok = np.flatnonzero(np.isfinite(d))
    w = np.maximum(0.0, 1.0 - (d[ok] - d[k0]) / (TIE * max(R[k0], 1e-300)))
    kinks, which = [], []
    for k in ok[w > 0]:  # the few vertices critical together
        normals = theta1[k] + np.array([alpha[k], -alpha[k]])
        rel = _line(normals + math.pi / 2 - heading)  # the crack line, from the heading
        toward = wrap_angle(phi[k] - heading)
        j = int(np.argmin(np.abs(wrap_angle(rel - toward))))
        kinks.append(rel[j])
        which.append(j if alpha[k] > 0 else -1)
    w = w[w > 0]
    kinks, which = np.array(kinks), np.array(which)
    mean = float(np.dot(w, kinks) / w.sum())
    if alpha[k0] > 0:
        share = np.array([w[which == j].sum() for j in (0, 1)]) / w.sum()
        if (share >= BRANCH_SHARE).all():
            two = [float(np.dot(w[which == j], kinks[which == j]) / w[which == j].sum())
                   for j in (0, 1)]
            if abs(two[0] - two[1]) > 2 * math.pi / sides:
                first = 0 if share[0] > share[1] or (share[0] == share[1] and
                                                      two[0] >= two[1]) else 1
                return two[first], two[1 - first]
    return mean, None


def _traction_kink(tip, heading, radius, points, triangles, stress, material,
                   candidates) -> float:
    """The traction rule's direction (rad, from the heading): MTS with the traction of the
    weighted mean stress within ``AVERAGE_REACH`` r of the tip (:func:`_traction_ahead`)
    on the plane straight ahead, normal for K_I and shear for K_II. Where that plane is
    closed (no tension across it) there is no mixity to read: straight on. Grown on the
    traction across a kinked plane instead, by the 70.5 deg of pure mode II that a small
    shear gives, tips turned Petersson's beam back at the top of its ligament, where the
    stress along the crack is tensile (2 MPa) and the stress across it compressive."""
    ahead = _traction_ahead(tip, heading, radius, points, triangles, stress, material,
                            candidates)
    if ahead is None:
        return 0.0
    t_n, t_s, _ = ahead
    if not t_n > 0.0 or t_s == 0.0:
        return 0.0
    return float(2.0 * math.atan((t_n - math.sqrt(t_n * t_n + 8.0 * t_s * t_s))
                                 / (4.0 * t_s)))


def _traction_ahead(tip, heading, radius, points, triangles, stress, material,
                    candidates) -> tuple[float, float, int] | None:
    """The traction (normal, shear; Pa) on the plane straight ahead of ``tip`` of the
    stress averaged within ``AVERAGE_REACH`` ``radius`` of it (each triangle of the
    material at the tip weighted by its area and a Gaussian of its distance, standard
    deviation ``radius``), and that material; None where no material lies ahead."""
    cand = near_triangles(tip, AVERAGE_REACH * radius, points, triangles, candidates)
    p = points[triangles[cand]]
    rho2 = ((p.mean(axis=1) - tip) ** 2).sum(axis=1) / radius**2
    t = np.array([math.cos(heading), math.sin(heading)])
    at = locate((tip + 1e-3 * radius * t)[None, :], points, triangles, cand)[0]
    area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    w = np.where(rho2 <= AVERAGE_REACH**2, area * np.exp(-0.5 * rho2), 0.0)
    if at >= 0:
        w = np.where(material[cand] == material[at], w, 0.0)
    if not w.sum() > 0 or at < 0:
        return None
    sx, sy, txy = (w[:, None] * stress[cand]).sum(axis=0) / w.sum()
    n = np.array([-t[1], t[0]])  # the continuation plane's normal, counter-clockwise
    t_n = sx * n[0] ** 2 + sy * n[1] ** 2 + 2.0 * txy * n[0] * n[1]
    t_s = sx * t[0] * n[0] + sy * t[1] * n[1] + txy * (t[0] * n[1] + t[1] * n[0])
    return float(t_n), float(t_s), int(material[at])


def _margin_ahead(tip, direction, radius, points, triangles, stress, material, f_t,
                  cand) -> float | None:
    """How far the normal stress across a crack line heading ``direction`` from ``tip``
    stays below the strength (Pa; negative: past it), the least over the points
    :data:`READ_AT` of ``radius`` ahead (as :func:`vertex_stress` interpolates the stress),
    up to where the line leaves the material; None where it leaves at once. Read close to
    the tip too, because a tip whose faces behind have yielded up to it has fallen behind
    the process zone whatever the stress a radius ahead (in compression near the top of a
    bent beam): it must grow, or the material at the tip would carry more than f_t."""
    u = np.array([math.cos(direction), math.sin(direction)])
    n = np.array([-u[1], u[0]])
    q = tip[None, :] + radius * np.asarray(READ_AT)[:, None] * u[None, :]
    tri = locate(q, points, triangles, cand)
    inside = np.cumprod(tri >= 0).astype(bool)  # up to where the line leaves the material
    if not inside.any():
        return None
    q, tri = q[inside], tri[inside]
    s = vertex_stress(q, tri, points, triangles, stress, material, cand)
    t_n = s[:, 0] * n[0] ** 2 + s[:, 1] * n[1] ** 2 + 2 * s[:, 2] * n[0] * n[1]
    return float((f_t[material[tri]] - t_n).min())


def williams_hoop(theta: np.ndarray) -> np.ndarray:
    """(k, 5) angular functions of the hoop stress at a fixed radius, from the first terms of
    Williams' expansion with traction-free faces: K_I and K_II (r^-1/2), T (r^0) and the
    two r^1/2 terms."""
    h = 0.5 * theta
    return np.column_stack([np.cos(h) ** 3, -np.sin(h) * np.cos(h) ** 2, np.sin(theta) ** 2,
                            np.cos(h) - np.cos(5 * h) / 5, np.sin(h) - np.sin(5 * h)])


def _hoop_kink(tip, heading, radius, sides, points, triangles, cand, stress,
               material) -> float | None:
    """Where the hoop stress peaks on the circle (rad, from the heading), or None where the
    circle meets more than one material.

    The triangle stresses are sampled along the circle and the hoop stress fitted by least
    squares with :func:`williams_hoop`; the fit's maximum is the direction. The fit averages
    the scatter of the constant-stress triangles, which at five triangles per radius would
    otherwise move the maximum by several degrees, and keeps mode I symmetric. Williams'
    expansion holds in one material round the tip: on a circle across a contour (a tip
    near or on an inclusion) the pole rule, each vertex in its own material, decides; and
    so it does where no hoop stress ahead is tensile (a tip failing in compression-shear,
    which the maximum tangential stress does not describe).
    """
    m = HOOP_SAMPLES * sides
    rel = wrap_angle(2 * math.pi * (np.arange(m) + 0.5) / m)
    rel = rel[np.abs(wrap_angle(rel - math.pi)) > math.pi / sides]  # not on the crack faces
    phi = heading + rel
    q = tip[None, :] + radius * np.column_stack([np.cos(phi), np.sin(phi)])
    tri = locate(q, points, triangles, cand)
    ok = tri >= 0
    if len(np.unique(material[tri[ok]])) > 1:
        return None
    rel, phi, s = rel[ok], phi[ok], stress[tri[ok]]
    c, sn = np.cos(phi), np.sin(phi)
    hoop = s[:, 0] * sn * sn + s[:, 1] * c * c - 2 * s[:, 2] * sn * c
    coef = np.linalg.lstsq(williams_hoop(rel), hoop, rcond=None)[0]
    # the maximum ahead of the faces: a fit across a bimaterial contour (where the expansion
    # does not hold) can peak on the faces themselves, and a crack never turns back
    grid = np.linspace(-math.pi, math.pi, 3601)[1:-1]
    grid = grid[np.abs(grid) <= math.pi - 2 * math.pi / sides]
    fit = williams_hoop(grid) @ coef
    j = int(np.argmax(fit))
    if not fit[j] > 0:  # no tension ahead (a tip failing in compression-shear): no MTS
        return None
    if 0 < j < len(grid) - 1:  # a parabola through the best three grid points
        y0, y1, y2 = fit[j - 1], fit[j], fit[j + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            return float(grid[j] + 0.5 * (grid[1] - grid[0]) * (y0 - y2) / den)
    return float(grid[j])
