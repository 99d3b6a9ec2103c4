"""Cross-checks of what the analyses model, made when a scene is built: crack propagation
(``[fracture]``, ``[[cracks]]``), explicit dynamics (``[dynamics]``), and the combinations
that no analysis solves yet. Each failure is a :class:`~.values.SceneError` naming its key."""

from __future__ import annotations

import numpy as np

from .boundary_checks import check_inside, tolerance
from .values import MISSING_VALUE, VOID, SceneError


def check_fracture(s) -> None:
    """Bonds only on solid inclusions; initial cracks inside the domain and not of zero
    length; with ``[fracture]``, something that can crack and a tip radius r, from
    ``tip_radius`` or G_F, smaller than the domain and not below the increment."""
    for i, inc in enumerate(s.inclusions):
        if inc.bond is not None and inc.material == VOID:
            raise SceneError(f"inclusions[{i}].bond", inc.bond, "a hole (material = 'void') "
                             "has no contour to bond")
    W, H = s.grid.extent
    tol = tolerance(s)
    for i, crack in enumerate(s.cracks):
        for end in ("start", "end"):
            p = getattr(crack, end)
            if not (-tol <= p[0] <= W + tol and -tol <= p[1] <= H + tol):
                raise SceneError(f"cracks[{i}].{end}", list(p), f"lies outside the domain "
                                 f"[0, {W:g}] x [0, {H:g}] (coordinates are global, origin at "
                                 "the bottom-left corner)")
        if crack.length <= tol:
            raise SceneError(f"cracks[{i}].end", list(crack.end), "is the crack's start: a "
                             "crack needs a length")
    f = s.fracture
    for i, crack in enumerate(s.cracks):
        if crack.cohesive and (f is None or not f.cohesive):
            raise SceneError(f"cracks[{i}].faces", crack.faces, "needs [fracture] faces = "
                             "'cohesive' (the faces' softening curve is the run's)")
    if f is None:
        return
    crackable = {name: m for name, m in s.materials.items() if m.crackable}
    if not crackable and all(inc.bond is None for inc in s.inclusions):
        raise SceneError("materials", sorted(s.materials), "nothing can crack under "
                         "[fracture]: no material has f_t and no inclusion has a bond")
    if f.tip_radius is None and not crackable:
        raise SceneError("fracture.tip_radius", MISSING_VALUE, "give it: only inclusion bonds "
                         "can crack here, and r is a material length")
    if f.cohesive:
        check_cohesive_faces(f, crackable)
    if f.tip_radius is None and not f.cohesive:
        for name, m in crackable.items():
            if m.G_F is None:
                raise SceneError("fracture.tip_radius", MISSING_VALUE, f"give it, or G_F on "
                                 f"material {name!r} (r then follows from l_ch = "
                                 "E G_F / f_t^2)")
    side = min(W, H)
    if f.tip_radius is not None:
        if f.tip_radius >= side:
            raise SceneError("fracture.tip_radius", f.tip_radius, f"must be smaller than the "
                             f"smaller side of the domain ({side:g} m)")
        r_min, where = f.tip_radius, "fracture.tip_radius"
    else:
        r_min = where = None
        for name, m in crackable.items():
            r = f.radius(m, s.mesh.size)
            if r >= side:
                raise SceneError(f"materials.{name}.G_F", m.G_F, f"gives r = {r:.3g} m from "
                                 f"l_ch = E G_F / f_t^2 = {m.characteristic_length:.3g} m "
                                 f"({f.direction!r}), not smaller than the smaller side of the "
                                 f"domain ({side:g} m); give fracture.tip_radius")
            if r_min is None or r < r_min:
                r_min, where = r, f"material {name!r}, " + (
                    "from the mesh size (cohesive faces)" if f.cohesive else "from G_F")
    if f.increment is not None and r_min is not None and f.increment > r_min:
        raise SceneError("fracture.increment", f.increment, f"is larger than the tip radius "
                         f"r = {r_min:.3g} m ({where}); the default is r/2")


def check_cohesive_faces(f, crackable: dict) -> None:
    """Cohesive faces need ``G_F`` on every crackable material (the area under the softening
    curve), and one strength and fracture energy for all of them: the faces' law is one
    curve for the run."""
    if not crackable:
        raise SceneError("fracture.faces", f.faces, "needs a crackable material (f_t and "
                         "G_F): only inclusion bonds crack here, and their contours debond")
    for name, m in crackable.items():
        if m.G_F is None:
            raise SceneError(f"materials.{name}.G_F", MISSING_VALUE, "is required by "
                             "fracture.faces = 'cohesive' (the area under the softening curve)")
    laws = {(m.f_t, m.G_F) for m in crackable.values()}
    if len(laws) > 1:
        raise SceneError("fracture.faces", f.faces, "cohesive faces take one f_t and G_F for "
                         "the run; the crackable materials " + ", ".join(
                             repr(n) for n in sorted(crackable)) + " differ")


def check_dynamics(s) -> None:
    """Time functions and probes only with ``[dynamics]``; a dynamic run has a density for
    every material it meshes, probes inside the material, and none of what it does not
    model (crack propagation, effective laws, platens, temperature changes, load steps)."""
    d = s.dynamics
    if d is None:
        for i, ld in enumerate(s.loads):
            if ld.time is not None:
                raise SceneError(f"loads[{i}].time", ld.time.kind, "is read only by a dynamic "
                                 "run: add a [dynamics] section, or leave it out")
        if s.probes:
            raise SceneError("probes", [list(p.at) for p in s.probes], "are read only by a "
                             "dynamic run: add a [dynamics] section, or leave them out")
        return
    used = {s.elements.material, *(ov.material for ov in s.elements.override),
            *(inc.material for inc in s.inclusions)} - {VOID}
    for name in sorted(used):
        m = s.materials[name]
        if m.rho is None:
            raise SceneError(f"materials.{name}.rho", MISSING_VALUE, "is required by "
                             "[dynamics]: the nodal masses are density times the dual cells")
        if m.law is not None and m.law.effective:
            raise SceneError(f"materials.{name}.law", m.law.kind, "a dynamic run is linear "
                             "elastic; leave the effective law out")
    if s.fracture is not None:
        raise SceneError("fracture", "[fracture]", "crack propagation is a static analysis: "
                         "[fracture] and [dynamics] cannot be combined")
    if s.cracks:
        raise SceneError("cracks", len(s.cracks), "cracks are a static analysis: [[cracks]] "
                         "and [dynamics] cannot be combined")
    if s.steps.count != 1:
        raise SceneError("steps.count", s.steps.count, "a dynamic run follows the loads' time "
                         "functions (time = {...}), not load steps: leave [steps] out")
    for i, ld in enumerate(s.loads):
        if ld.kind == "platen":
            raise SceneError(f"loads[{i}].kind", ld.kind, "a platen is not modelled by a "
                             "dynamic run; load the edge by a traction or a displacement")
        if ld.kind == "temperature":
            raise SceneError(f"loads[{i}].kind", ld.kind, "a temperature change is not "
                             "modelled by a dynamic run (its stresses would leave out the "
                             "imposed strain)")
    if isinstance(d.velocity, dict):
        for name in d.velocity:
            if name not in s.materials:
                raise SceneError(f"dynamics.velocity.{name}", list(d.velocity[name]),
                                 "unknown material; defined: "
                                 + ", ".join(repr(m) for m in s.materials))
    for i, p in enumerate(s.probes):
        check_inside(s, f"probes[{i}].at", p.at)
    names = [p.name for p in s.probes if p.name is not None]
    for i, p in enumerate(s.probes):
        if p.name is not None and names.count(p.name) > 1:
            raise SceneError(f"probes[{i}].name", p.name, "is the name of another probe")


def check_solver(s) -> None:
    """The cross-checks that read the solver options (:meth:`~.spec.Scene.with_solver` makes
    them again): dynamic relaxation solves bonded linear scenes, so contact, cracks and
    effective laws are refused before any work. A dynamic run reads no solver options."""
    if s.dynamics is None and s.solver.method == "decm" and s.relaxed_sides() and \
            (s.fracture is not None or s.cracks):
        raise SceneError("solver.method", "decm", "cracks together with contact or cohesive "
                         "interfaces: the paper's sweeps do not debond the sides a crack "
                         "cuts; use decm-fast, decm-direct or monolithic")
    if s.dynamics is not None or s.solver.method != "dynamic-relaxation":
        return
    why = None
    if s.relaxed_sides():
        why = "contact and cohesive interfaces (the pair condensation would relax once per pair)"
    elif s.fracture is not None or s.cracks:
        why = "cracks"
    elif s.effective_laws:
        why = "effective laws"
    if why is not None:
        raise SceneError("solver.method", "dynamic-relaxation", f"solves bonded linear "
                         f"scenes, not {why}: use decm-fast, decm-direct or monolithic")


def check_crack_scope(s) -> None:
    """Cracks (``[fracture]`` or ``[[cracks]]``) and interfaces are one pair problem: free
    faces beside contact or brittle cohesive interfaces settled by the contact settles
    (:mod:`decm_fast.contact.pair_frames`), cohesive faces beside any interface and free
    faces beside softening joints (``G_F``) by the joints' Newton method
    (:mod:`decm_fast.contact.face_joints`); effective laws take their secant iterations
    around those pair solves (:mod:`decm_fast.analysis.crack_secant`). Refused: an initial
    crack that reaches a relaxed side (a crack keeps a tip size away from an interface: it stops
    there or crosses it, :mod:`decm_fast.fracture.interfaces`)."""
    if not (s.fracture is not None or s.cracks):
        return
    if not s.relaxed_sides():
        return
    seg, keys = s.relaxed_segments()
    for i, c in enumerate(s.cracks):
        dist = segment_distance(np.array(c.start, float), np.array(c.end, float), seg)
        if (dist <= 1e-6 * max(s.grid.extent)).any():
            a, b = keys[int(np.argmin(dist))]
            raise SceneError(f"cracks[{i}]", [list(c.start), list(c.end)],
                             f"reaches the relaxed side between elements {list(a)} and "
                             f"{list(b)}: a crack ends a tip size away from an interface "
                             "(a tip stops there or crosses it); move it off the side")


def segment_distance(p: np.ndarray, q: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """The distance from the segment p-q to each segment ``seg`` (k, 2, 2); 0 where they
    cross."""
    a, b = seg[:, 0], seg[:, 1]

    def to_segment(x, lo, hi):  # from the points x to the segments lo-hi
        d = hi - lo
        t = np.clip(((x - lo) * d).sum(axis=-1) / np.maximum((d * d).sum(axis=-1), 1e-300),
                    0.0, 1.0)
        return np.hypot(*(lo + t[..., None] * d - x).T)

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    P, Q = np.broadcast_to(p, a.shape), np.broadcast_to(q, a.shape)
    dist = np.minimum.reduce([to_segment(P, a, b), to_segment(Q, a, b),
                              to_segment(a, P, Q), to_segment(b, P, Q)])
    s1, s2 = cross(Q - P, a - P), cross(Q - P, b - P)
    s3, s4 = cross(b - a, P - a), cross(b - a, Q - a)
    return np.where((s1 * s2 < 0) & (s3 * s4 < 0), 0.0, dist)
