"""Cross-checks of the boundary conditions, made when a scene is built: supports, interfaces,
point loads and platens lie where they can act, and hold the body without driving a DOF
twice. Each failure is a :class:`~.values.SceneError` naming its key."""

from __future__ import annotations

import numpy as np

from .domain import void_elements
from .geometry import point_in_polygon
from .values import VOID, SceneError


def tolerance(s) -> float:
    """How far off a line (m) a global position may lie and still be on it."""
    return 1e-9 * max(s.grid.extent)


def edge_ends(edge, W, H):
    """The two ends of a domain edge."""
    return {"bottom": (np.array([0.0, 0.0]), np.array([W, 0.0])),
            "top": (np.array([0.0, H]), np.array([W, H])),
            "left": (np.array([0.0, 0.0]), np.array([0.0, H])),
            "right": (np.array([W, 0.0]), np.array([W, H]))}[edge]


def check_inside(s, key, p) -> None:
    """The global point ``p`` lies in the domain and not in a hole."""
    W, H = s.grid.extent
    tol = tolerance(s)
    if not (-tol <= p[0] <= W + tol and -tol <= p[1] <= H + tol):
        raise SceneError(key, list(p), f"lies outside the domain [0, {W:g}] x [0, {H:g}] "
                         "(coordinates are global, origin at the bottom-left corner)")
    g = s.grid
    xl, yl = g.x_lines(), g.y_lines()
    void = void_elements(s)
    if void.any():
        holders = [(r, c) for r in range(g.rows) for c in range(g.cols)
                   if xl[c] - tol <= p[0] <= xl[c + 1] + tol
                   and yl[r + 1] - tol <= p[1] <= yl[r] + tol]
        if all(void[rc] for rc in holders):
            raise SceneError(key, list(p), f"lies in the void (absent) element "
                             f"{list(holders[0])}: there is no material there")
    for r in range(g.rows):
        for c in range(g.cols):
            x0, y0 = xl[c], yl[r + 1]
            if not (x0 <= p[0] <= xl[c + 1] and y0 <= p[1] <= yl[r]):
                continue
            for i, inc in enumerate(s.inclusions):
                if inc.material == VOID and inc.applies_to(r, c):
                    poly = inc.contour(s.mesh.inclusion_size)
                    if point_in_polygon(np.array([p[0] - x0, p[1] - y0]), poly, strict=True):
                        raise SceneError(key, list(p), f"lies inside the hole inclusions[{i}] "
                                         f"of element [{r}, {c}]")


def free_sides(s) -> list:
    """The element sides on the outer boundary of the elements that exist (next to the
    outside of the grid or to a void element): ``(axis, line, lo, hi)``, axis 0 for a
    horizontal side at y = line spanning x in [lo, hi], axis 1 for a vertical one."""
    g = s.grid
    xl, yl = g.x_lines(), g.y_lines()
    solid = np.pad(~void_elements(s), 1)  # the outside of the grid is no material
    inner = solid[1:-1, 1:-1]
    out = []
    # row r's bottom is line r + 1 (y_lines runs top to bottom); column c's left is line c
    for axis, facing, line_of in ((0, solid[2:, 1:-1], 1), (0, solid[:-2, 1:-1], 0),
                                  (1, solid[1:-1, :-2], 0), (1, solid[1:-1, 2:], 1)):
        for r, c in zip(*np.nonzero(inner & ~facing)):
            r, c = int(r), int(c)
            if axis == 0:
                out.append((0, yl[r + line_of], xl[c], xl[c + 1]))
            else:
                out.append((1, xl[c + line_of], yl[r + 1], yl[r]))
    return out


def check_segment(s, key, seg) -> None:
    """A ``segment`` lies along the outer boundary of the elements that exist: horizontal or
    vertical, and every part of it on a free side (:func:`free_sides`)."""
    tol = tolerance(s)
    a, b = np.asarray(seg[0], float), np.asarray(seg[1], float)
    shown = [list(seg[0]), list(seg[1])]
    if abs(a[1] - b[1]) <= tol:
        axis, line, lo, hi = 0, a[1], min(a[0], b[0]), max(a[0], b[0])
    elif abs(a[0] - b[0]) <= tol:
        axis, line, lo, hi = 1, a[0], min(a[1], b[1]), max(a[1], b[1])
    else:
        raise SceneError(key, shown, "is not along the boundary: the boundary of a grid of "
                         "rectangles runs horizontally and vertically only")
    parts = sorted((p_lo, p_hi) for ax, ln, p_lo, p_hi in free_sides(s)
                   if ax == axis and abs(ln - line) <= tol)
    reach = lo
    for p_lo, p_hi in parts:  # the free sides on the line cover [lo, hi] without a gap
        if p_lo <= reach + tol:
            reach = max(reach, p_hi)
    if not parts or reach < hi - tol or min(p for p, _ in parts) > lo + tol:
        raise SceneError(key, shown, "is not along the outer boundary of the elements that "
                         "exist (the domain's edges and the sides next to void elements)")


def edge_parts(s, edge) -> list:
    """The parts of a domain edge that exist, as segments: the whole edge, or with void
    elements the free sides of the elements that exist along it."""
    W, H = s.grid.extent
    if not void_elements(s).any():
        return [edge_ends(edge, W, H)]
    axis, line = {"bottom": (0, 0.0), "top": (0, H), "left": (1, 0.0), "right": (1, W)}[edge]
    tol = tolerance(s)
    out = []
    for ax, ln, lo, hi in free_sides(s):
        if ax == axis and abs(ln - line) <= tol:
            out.append((np.array([lo, ln]), np.array([hi, ln])) if axis == 0 else
                       (np.array([ln, lo]), np.array([ln, hi])))
    return out


def check_edge(s, key, edge) -> None:
    """Some of the domain edge ``edge`` exists (void elements may take all of it away)."""
    if not edge_parts(s, edge):
        raise SceneError(key, edge, "has no part that exists: every element along this edge "
                         "is void")


def places(s, item) -> list:
    """Where a support or a displacement acts, as segments (a point: a segment of length
    zero)."""
    if item.edge is not None:
        return edge_parts(s, item.edge)
    if item.segment is not None:
        return [tuple(np.asarray(p, float) for p in item.segment)]
    p = np.asarray(item.point if hasattr(item, "point") and item.point is not None
                   else item.at, float)
    return [(p, p)]


def places_overlap(P, Q, tol) -> bool:
    """Whether two places share a stretch of positive length, or one's point lies on the
    other (two segments touching at their ends, as two edges at a corner do, are
    allowed)."""
    for a, b in P:
        for c, d in Q:
            t = b - a
            L = float(np.linalg.norm(t))
            if L <= tol:  # a point of P on the segment of Q
                a, b, c, d, t, L = c, d, a, b, d - c, float(np.linalg.norm(d - c))
                if L <= tol:
                    if np.linalg.norm(a - c) <= tol:
                        return True
                    continue
                q = c - a
                if abs(t[0] * q[1] - t[1] * q[0]) <= tol * L and \
                        -tol <= float(q @ t) / L <= L + tol:
                    return True
                continue
            n = np.array([-t[1], t[0]]) / L
            if abs(float((c - a) @ n)) > tol or abs(float((d - a) @ n)) > tol:
                continue
            u = t / L
            s0, s1 = sorted((float((c - a) @ u), float((d - a) @ u)))
            if s1 - s0 <= tol:  # a point of Q on the segment of P, its ends included
                if -tol <= s0 <= L + tol:
                    return True
                continue
            if min(L, s1) - max(0.0, s0) > tol:
                return True
    return False


def check_supports(s) -> None:
    """Supports exist, lie in the domain and, with the displacement control, hold every
    rigid-body motion; no DOF is driven twice."""
    if not s.supports and s.dynamics is None:
        raise SceneError("supports", [], "at least one support is needed; without one the "
                         "stiffness is singular")
    W, H = s.grid.extent
    tol = tolerance(s)
    fixed_pts = []
    for i, sup in enumerate(s.supports):
        if sup.point is not None:
            check_inside(s, f"supports[{i}].point", sup.point)
            fixed_pts.append((np.asarray(sup.point), sup.components))
        else:
            if sup.segment is not None:
                check_segment(s, f"supports[{i}].segment", sup.segment)
            else:
                check_edge(s, f"supports[{i}].edge", sup.edge)
            for a, b in places(s, sup):
                for p in (a, b, 0.5 * (a + b)):
                    fixed_pts.append((p, sup.components))
    driven = {}  # (edge, component) -> load index: displacement control holds the body too
    for i, ld in enumerate(s.loads):
        if ld.kind == "traction" and ld.segment is not None:
            check_segment(s, f"loads[{i}].segment", ld.segment)
        if ld.edge is not None:
            check_edge(s, f"loads[{i}].edge", ld.edge)
        if ld.kind != "displacement":
            continue
        if ld.segment is not None:
            check_segment(s, f"loads[{i}].segment", ld.segment)
        elif ld.at is not None:
            check_inside(s, f"loads[{i}].at", ld.at)
        for c in ld.components:
            for j, sup in enumerate(s.supports):
                if c not in sup.components:
                    continue
                if ld.edge is not None and sup.edge == ld.edge:
                    raise SceneError(f"loads[{i}].value", list(ld.value), f"imposes "
                                     f"{'xy'[c]} on edge {ld.edge!r}, which supports[{j}] "
                                     "already fixes")
                if (ld.edge is None or sup.edge is None) and \
                        places_overlap(places(s, ld), places(s, sup), tol):
                    key = "segment" if ld.segment is not None else \
                        "at" if ld.at is not None else "edge"
                    raise SceneError(f"loads[{i}].{key}", getattr(ld, key), f"imposes "
                                     f"{'xy'[c]} where supports[{j}] already fixes it")
            if ld.edge is not None and (ld.edge, c) in driven:
                raise SceneError(f"loads[{i}].value", list(ld.value), f"imposes {'xy'[c]} on "
                                 f"edge {ld.edge!r}, as loads[{driven[ld.edge, c]}] does")
            for j, other in enumerate(s.loads[:i]):
                if other.kind == "displacement" and c in other.components and \
                        (ld.edge is None or other.edge is None) and \
                        places_overlap(places(s, ld), places(s, other), tol):
                    raise SceneError(f"loads[{i}].value", list(ld.value), f"imposes "
                                     f"{'xy'[c]} at {ld.where}, as loads[{j}] does")
            if ld.edge is not None:
                driven[ld.edge, c] = i
        for a, b in places(s, ld):
            for p in (a, b, 0.5 * (a + b)):
                fixed_pts.append((p, ld.components))
    if s.dynamics is None:  # the masses hold a free body in a dynamic run
        check_rigid_modes(fixed_pts, s.supports)


def check_rigid_modes(fixed_pts, supports) -> None:
    """The held points and components leave no rigid-body motion free."""
    rows = []
    for p, comps in fixed_pts:
        for c in comps:
            # rigid modes: translation x, translation y, rotation about the origin
            rows.append([1.0, 0.0, -p[1]] if c == 0 else [0.0, 1.0, p[0]])
    A = np.asarray(rows)
    rank = np.linalg.matrix_rank(A / np.maximum(np.abs(A).max(axis=0), 1e-300), tol=1e-9)
    if rank < 3:
        names = [f"edge {s.edge!r}" if s.edge else f"point {list(s.point)}" if s.point
                 else f"segment {[list(p) for p in s.segment]}" for s in supports]
        raise SceneError("supports", [f"{n} fix {list(s.fix)}" for n, s in zip(names, supports)],
                         "leave a rigid-body motion free; the stiffness would be singular")


def check_interfaces(s) -> None:
    """Interface sides exist in the grid, and no point load or support sits on a relaxed
    side (its twin nodes separate there)."""
    g = s.grid
    for i, spec in enumerate(s.interfaces):
        key = f"interfaces[{i}]"
        if spec.sides is not None:
            for j, ((r1, c1), (r2, c2)) in enumerate(spec.sides):
                pair, where = [[r1, c1], [r2, c2]], f"{key}.sides[{j}]"
                for r, c in ((r1, c1), (r2, c2)):
                    if not (0 <= r < g.rows and 0 <= c < g.cols):
                        raise SceneError(where, pair, f"element [{r}, {c}] is outside the "
                                         f"{g.rows} x {g.cols} grid")
                if abs(r1 - r2) + abs(c1 - c2) != 1:
                    raise SceneError(where, pair, "these elements do not share a side")
        if spec.rows is not None:
            for r in spec.rows:
                if not 0 <= r < g.rows - 1:
                    raise SceneError(f"{key}.rows", list(spec.rows), f"row {r} has no side below "
                                     f"it inside the grid (rows 0..{g.rows - 2} do)")
        if spec.cols is not None:
            for c in spec.cols:
                if not 0 <= c < g.cols - 1:
                    raise SceneError(f"{key}.cols", list(spec.cols), f"column {c} has no side "
                                     f"right of it inside the grid (columns 0..{g.cols - 2} do)")
        if spec.between == "rows" and g.rows < 2 or spec.between == "cols" and g.cols < 2:
            raise SceneError(f"{key}.between", spec.between, f"the {g.rows} x {g.cols} grid has "
                             "no such sides")
    relaxed = s.relaxed_sides()
    if not relaxed:
        return
    check_softening_joints(s, relaxed)
    xl, yl = g.x_lines(), g.y_lines()
    tol = tolerance(s)

    def on_relaxed(p):
        for (ra, ca), (rb, cb) in relaxed:
            if ra == rb:  # vertical side at x = xl[cb], rows span
                if abs(p[0] - xl[cb]) <= tol and yl[ra + 1] - tol <= p[1] <= yl[ra] + tol:
                    return (ra, ca), (rb, cb)
            elif abs(p[1] - yl[rb]) <= tol and xl[ca] - tol <= p[0] <= xl[ca + 1] + tol:
                return (ra, ca), (rb, cb)
        return None

    for i, ld in enumerate(s.loads):
        if ld.kind in ("point", "displacement") and ld.at is not None and \
                (side := on_relaxed(ld.at)):
            raise SceneError(f"loads[{i}].at", list(ld.at), f"lies on the relaxed side between "
                             f"elements {list(side[0])} and {list(side[1])}: its twin nodes "
                             "separate there, so the load has no single node; move it off")
    for i, sup in enumerate(s.supports):
        if sup.point is not None and (side := on_relaxed(sup.point)):
            raise SceneError(f"supports[{i}].point", list(sup.point), "lies on the relaxed side "
                             f"between elements {list(side[0])} and {list(side[1])}")


def check_softening_joints(s, relaxed: dict) -> None:
    """Softening joints (``G_F``) are settled by their own Newton method
    (:mod:`decm_fast.contact.joints`, contact and brittle pairs beside them included), only
    in a static run."""
    if not any(sp.softens for sp in relaxed.values()):
        return
    i = next(k for k, sp in enumerate(s.interfaces) if sp.softens)
    if s.dynamics is not None:
        raise SceneError(f"interfaces[{i}].G_F", s.interfaces[i].G_F, "softening joints are "
                         "a static analysis: the explicit run's contact does not soften")


def check_loads(s) -> None:
    """Point loads lie in the domain; at most one temperature change, and it acts on some
    material."""
    first_temperature = None
    for i, ld in enumerate(s.loads):
        key = f"loads[{i}]"
        if ld.kind == "point":
            check_inside(s, f"{key}.at", ld.at)
        if ld.kind == "temperature":
            if first_temperature is not None:
                raise SceneError(f"{key}.kind", ld.kind, f"a second temperature load (the first "
                                 f"is loads[{first_temperature}]); the change is uniform, give "
                                 "one")
            first_temperature = i
            if all(m.alpha == 0.0 for m in s.materials.values()):
                raise SceneError(f"{key}.delta", ld.delta, "no material has a thermal expansion "
                                 "coefficient alpha, so this load would do nothing")


# the edges that share a corner node with each edge
ADJACENT = {"bottom": ("left", "right"), "top": ("left", "right"),
            "left": ("bottom", "top"), "right": ("bottom", "top")}


def faces_settled_with_joints(s) -> bool:
    """Whether the scene's cracks are settled with its interfaces by the joints' Newton
    method (cohesive faces beside any interface, free faces beside softening joints): every
    solve is then the one pair problem of :mod:`decm_fast.contact.face_joints`, platen
    included."""
    relaxed = s.relaxed_sides()
    return s.fracture is not None and bool(relaxed) and (
        s.fracture.cohesive or any(spec.softens for spec in relaxed.values()))


def check_platens(s) -> None:
    """A platen's edge moves as one in its components, so none of its nodes (corners
    included) may be held in them otherwise; it is solved with the contact pairs or by
    superposition on a linear bonded model, with crack growth only where the faces are
    settled with the joints (:func:`faces_settled_with_joints`), not with effective laws."""
    W, H = s.grid.extent
    tol = tolerance(s)
    for i, ld in enumerate(s.loads):
        if ld.kind != "platen":
            continue
        key = f"loads[{i}]"
        if (s.fracture is not None or s.cracks) and not faces_settled_with_joints(s):
            raise SceneError(f"{key}.kind", ld.kind, "a platen is not solved with crack "
                             "growth ([fracture] or [[cracks]]) yet, except where the faces "
                             "are settled with the interfaces' joints (cohesive faces beside "
                             "any interface, free faces beside softening joints)")
        effective = [k for k, m in s.materials.items()
                     if getattr(m, "law", None) is not None and m.law.effective]
        if effective:
            raise SceneError(f"{key}.kind", ld.kind, f"a platen is not solved with an "
                             f"effective law yet (materials.{effective[0]}.law)")
        a, b = edge_ends(ld.edge, W, H)
        shared = (ld.edge,) + ADJACENT[ld.edge]
        for c in ld.components:
            for j, sup in enumerate(s.supports):
                if sup.edge:
                    on_edge = sup.edge in shared
                elif sup.segment is not None:
                    on_edge = places_overlap([(a, b)], places(s, sup), tol)
                else:  # a held point on the platen's edge: off it by less than tol
                    t, q = b - a, np.asarray(sup.point) - a
                    on_edge = abs(t[0] * q[1] - t[1] * q[0]) <= tol * np.linalg.norm(t)
                if c in sup.components and on_edge:
                    raise SceneError(f"{key}.value", {"xy"[c]: ld.value[c]}, f"moves edge "
                                     f"{ld.edge!r} as one in {'xy'[c]}, but supports[{j}] "
                                     "holds some of its nodes there")
            for j, other in enumerate(s.loads):
                if j == i or other.kind not in ("displacement", "platen") or \
                        c not in other.components:
                    continue
                if other.kind == "displacement" and other.edge is None and \
                        places_overlap([(a, b)], places(s, other), tol) or \
                        other.kind == "displacement" and other.edge in shared or \
                        other.kind == "platen" and other.edge in ADJACENT[ld.edge]:
                    raise SceneError(f"{key}.value", {"xy"[c]: ld.value[c]}, f"moves edge "
                                     f"{ld.edge!r} as one in {'xy'[c]}, but loads[{j}] "
                                     f"({other.kind} on edge {other.edge!r}) holds some of "
                                     "its nodes there")
