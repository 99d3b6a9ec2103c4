"""Cross-checks of a whole scene, made when it is built: names, indices, sizes, geometry,
supports, interfaces, loads and fracture. Each failure is a :class:`SceneError` naming its
key."""

from __future__ import annotations

import numpy as np

from .geometry import (
    next_vertices,
    point_in_polygon,
    points_in_polygon,
    polygons_overlap,
    signed_area,
)
from .values import MISSING_VALUE, VOID, SceneError, indices

# A scene that would create more nodes than this is refused before meshing.
MAX_NODES = 20_000_000
# Contour vertices per inclusion; more means inclusion_size is far too small for the shape.
MAX_CONTOUR = 200_000
# load steps times nodes: a bonded step costs about a microsecond per node (decm-fast), a
# contact or cracking one more; beyond this a run takes hours
MAX_NODE_STEPS = 2e9


def check_types(scene, expected: dict, optional=()) -> None:
    """Every section, list entry and material is of the expected class (``name -> class``);
    the sections named in ``optional`` may also be ``None``."""
    for name, cls in expected.items():
        value = getattr(scene, name)
        if value is None and name in optional:
            continue
        if name == "materials":
            for k, m in value.items():
                if not isinstance(m, cls):
                    raise SceneError(f"materials.{k}", m, f"must be a {cls.__name__}")
        elif isinstance(value, tuple):
            for i, item in enumerate(value):
                if not isinstance(item, cls):
                    raise SceneError(f"{name}[{i}]", item, f"must be a {cls.__name__}")
        elif not isinstance(value, cls):
            raise SceneError(name, value, f"must be a {cls.__name__}")


def check_scene(s) -> None:
    """All cross-checks between sections, sizes first (the geometric checks build contours)."""
    check_materials(s)
    # where each inclusion goes first: an inclusion far larger than its element is its own
    # fault (its radius, say), not the mesh size's, whose point count it would blow up
    per_element = check_containment(s)
    check_size(s)
    check_inclusions(s, per_element)
    check_supports(s)
    check_interfaces(s)
    check_loads(s)
    check_platens(s)
    check_fracture(s)
    check_dynamics(s)


def _tolerance(s) -> float:
    return 1e-9 * max(s.grid.extent)


def check_materials(s) -> None:
    """Materials exist, 'void' is reserved, every material name used is defined."""
    g = s.grid
    if not s.materials:
        raise SceneError("materials", {}, "define at least one material")
    if VOID in s.materials:
        raise SceneError(f"materials.{VOID}", s.materials[VOID],
                         "the name 'void' is reserved for holes")
    known_material(s, "elements.material", s.elements.material)
    for i, ov in enumerate(s.elements.override):
        key = f"elements.override[{i}]"
        known_material(s, f"{key}.material", ov.material)
        indices(f"{key}.rows", ov.rows, g.rows)
        indices(f"{key}.cols", ov.cols, g.cols)
    for i, inc in enumerate(s.inclusions):
        known_material(s, f"inclusions[{i}].material", inc.material, allow_void=True)


def known_material(s, key, name, allow_void=False) -> None:
    """``name`` is a defined material (or 'void', for a hole, when ``allow_void``)."""
    if name == VOID and allow_void:
        return
    if name == VOID:
        raise SceneError(key, name, "an element cannot be made of 'void'")
    if name not in s.materials:
        raise SceneError(key, name, "unknown material; defined: "
                         + ", ".join(repr(m) for m in s.materials))


def node_estimate(s) -> tuple[float, float]:
    """Rough node counts of the matrix (from ``size``) and of the refined zones (contours)."""
    W, H = s.grid.extent
    # divide twice: size**2 may underflow to zero
    n = W * H / 0.433 / s.mesh.size / s.mesh.size
    m = 0.0
    for inc in s.inclusions:
        k = s.grid.n_elements if inc.elements == "all" else len(inc.elements)
        m += k * 4 * inc.extent() / s.mesh.inclusion_size * max(
            1.0, s.mesh.size / s.mesh.inclusion_size)
    return n, m


def check_size(s) -> None:
    """The mesh the scene asks for is not absurdly large."""
    matrix_nodes, contour_nodes = node_estimate(s)
    if matrix_nodes + contour_nodes > MAX_NODES:
        key = "size" if matrix_nodes >= contour_nodes else "inclusion_size"
        raise SceneError(f"mesh.{key}", getattr(s.mesh, key), f"would create about "
                         f"{matrix_nodes + contour_nodes:.3g} nodes (limit {MAX_NODES:.0e}); "
                         "use a larger size")
    steps = s.steps.count * (matrix_nodes + contour_nodes)
    if steps > MAX_NODE_STEPS:
        raise SceneError("steps.count", s.steps.count, f"with about "
                         f"{matrix_nodes + contour_nodes:.3g} nodes would solve "
                         f"{steps:.3g} node-steps (limit {MAX_NODE_STEPS:.0e}, hours on one "
                         "machine); use fewer steps or a coarser mesh")
    for i, inc in enumerate(s.inclusions):
        n = inc.perimeter() / s.mesh.inclusion_size
        if n > MAX_CONTOUR:
            raise SceneError("mesh.inclusion_size", s.mesh.inclusion_size,
                             f"would put about {n:.3g} points on the contour of inclusions[{i}] "
                             f"(limit {MAX_CONTOUR:,}); use a larger size")


def check_containment(s) -> dict:
    """Every inclusion lies inside each element it applies to (its bounding box: no contour
    is built yet). Returns the inclusions of each element, ``(row, col) -> [index]``."""
    g = s.grid
    per_element: dict[tuple[int, int], list[int]] = {}
    for i, inc in enumerate(s.inclusions):
        key = f"inclusions[{i}]"
        if inc.elements == "all":
            targets = [(r, c) for r in range(g.rows) for c in range(g.cols)]
        else:
            targets = list(inc.elements)
            for r, c in targets:
                if not (0 <= r < g.rows and 0 <= c < g.cols):
                    raise SceneError(f"{key}.elements", inc.elements,
                                     f"element [{r}, {c}] is outside the {g.rows} x {g.cols} grid")
        lo, hi = inc.bounding_box()
        for r, c in targets:
            w, h = g.widths[c], g.heights[r]
            et = 1e-9 * max(w, h)
            if lo[0] < -et or lo[1] < -et or hi[0] > w + et or hi[1] > h + et:
                if inc.shape == "polygon":
                    what = "vertices"
                else:
                    inside = -et <= inc.center[0] <= w + et and -et <= inc.center[1] <= h + et
                    what = ("radius" if inc.shape == "circle" else "semi_axes") if inside \
                        else "center"
                raise SceneError(f"{key}.{what}", getattr(inc, what),
                                 f"the inclusion leaves element [{r}, {c}] "
                                 f"(size {w:g} x {h:g}; coordinates are element-local)")
            per_element.setdefault((r, c), []).append(i)
    return per_element


# An inclusion thinner than this fraction of ``mesh.inclusion_size`` (its thickness
# 4 area / perimeter: the diameter of a circle, twice the width of a thin strip) is not
# meshed: an ellipse 0.02 m x 1e-9 m made Triangle fail ("invalid geometry").
THINNEST = 0.1


def check_inclusions(s, per_element: dict) -> None:
    """Each inclusion can be meshed (not thinner than :data:`THINNEST` of the inclusion
    size), the inclusions of each element (:func:`check_containment`) do not overlap, and
    its voids leave it some material."""
    g = s.grid
    for i, inc in enumerate(s.inclusions):
        p = inc.contour(s.mesh.inclusion_size)
        perimeter = float(np.linalg.norm(np.diff(p, axis=0, append=p[:1]), axis=1).sum())
        thickness = 4 * abs(signed_area(p)) / perimeter if perimeter > 0 else 0.0
        if not thickness >= THINNEST * s.mesh.inclusion_size:
            what = {"circle": "radius", "ellipse": "semi_axes", "polygon": "vertices"}[inc.shape]
            raise SceneError(f"inclusions[{i}].{what}", getattr(inc, what),
                             f"is too thin to mesh: its thickness (4 area / perimeter) "
                             f"{thickness:.3g} m is under {THINNEST:g} of mesh.inclusion_size "
                             f"= {s.mesh.inclusion_size:g} m; make it thicker, or give a "
                             "smaller inclusion_size")
    for (r, c), idx in per_element.items():
        # a discrete element is a rectangle of material: voids that leave none of it make
        # an element with no triangles (Triangle's output lacked them: a KeyError)
        voids = [i for i in idx if s.inclusions[i].material == VOID]
        if voids:
            area = sum(abs(signed_area(s.inclusions[i].contour(s.mesh.inclusion_size)))
                       for i in voids)
            if area >= (1 - 1e-9) * g.widths[c] * g.heights[r]:
                i = voids[-1]
                raise SceneError(f"inclusions[{i}]", s.inclusions[i].summary(),
                                 f"leaves no material in element [{r}, {c}]: an element must "
                                 "hold some (a hole the size of the element is a hole in the "
                                 "grid, which the DECM's rectangles do not model)")
        w, h = g.widths[c], g.heights[r]
        tol = 1e-9 * max(w, h)
        for i in idx:
            inc = s.inclusions[i]
            if inc.material != VOID:
                continue
            p = inc.contour(s.mesh.inclusion_size)
            q = next_vertices(p)
            along = ((np.abs(p[:, 0]) <= tol) & (np.abs(q[:, 0]) <= tol)) \
                | ((np.abs(p[:, 0] - w) <= tol) & (np.abs(q[:, 0] - w) <= tol)) \
                | ((np.abs(p[:, 1]) <= tol) & (np.abs(q[:, 1]) <= tol)) \
                | ((np.abs(p[:, 1] - h) <= tol) & (np.abs(q[:, 1] - h) <= tol))
            if along.any():
                raise SceneError(
                    f"inclusions[{i}]", inc.summary(),
                    f"is a void with an edge along a side of element [{r}, {c}]: the side's "
                    "points there would face nothing (and a support or a load there would "
                    "hold nothing); keep the void off the side by a mesh size, or let it "
                    "touch the side at points only (not supported yet along an edge)")
        for a in range(len(idx)):
            for b in range(a + 1, len(idx)):
                ia, ib = s.inclusions[idx[a]], s.inclusions[idx[b]]
                if inclusions_overlap(ia, ib, s.mesh.inclusion_size):
                    raise SceneError(f"inclusions[{idx[b]}]", ib.summary(),
                                     f"overlaps inclusions[{idx[a]}] in element [{r}, {c}]")


def inclusions_overlap(ia, ib, target: float) -> bool:
    """Whether two inclusions share area (touching at points or along edges is allowed)."""
    pa, pb = ia.contour(target), ib.contour(target)
    if polygons_overlap(pa, pb):
        return True
    # coincident contours neither cross nor have vertices strictly inside: test interiors
    qa, qb = ia.inner_point(pa), ib.inner_point(pb)
    return bool(points_in_polygon(qa[None], pb, strict=True)[0]
                or points_in_polygon(qb[None], pa, strict=True)[0])


def edge_ends(edge, W, H):
    """The two ends of a domain edge."""
    return {"bottom": (np.array([0.0, 0.0]), np.array([W, 0.0])),
            "top": (np.array([0.0, H]), np.array([W, H])),
            "left": (np.array([0.0, 0.0]), np.array([0.0, H])),
            "right": (np.array([W, 0.0]), np.array([W, H]))}[edge]


def check_inside(s, key, p) -> None:
    """The global point ``p`` lies in the domain and not in a hole."""
    W, H = s.grid.extent
    tol = _tolerance(s)
    if not (-tol <= p[0] <= W + tol and -tol <= p[1] <= H + tol):
        raise SceneError(key, list(p), f"lies outside the domain [0, {W:g}] x [0, {H:g}] "
                         "(coordinates are global, origin at the bottom-left corner)")
    g = s.grid
    xl, yl = g.x_lines(), g.y_lines()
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


def check_supports(s) -> None:
    """Supports exist, lie in the domain and, with the displacement control, hold every
    rigid-body motion; no DOF is driven twice."""
    if not s.supports and s.dynamics is None:
        raise SceneError("supports", [], "at least one support is needed; without one the "
                         "stiffness is singular")
    W, H = s.grid.extent
    fixed_pts = []
    for i, sup in enumerate(s.supports):
        if sup.point is not None:
            check_inside(s, f"supports[{i}].point", sup.point)
            fixed_pts.append((np.asarray(sup.point), sup.components))
        else:
            a, b = edge_ends(sup.edge, W, H)
            for p in (a, b, 0.5 * (a + b)):
                fixed_pts.append((p, sup.components))
    driven = {}  # (edge, component) -> load index: displacement control holds the body too
    for i, ld in enumerate(s.loads):
        if ld.kind != "displacement":
            continue
        for c in ld.components:
            for j, sup in enumerate(s.supports):
                if sup.edge == ld.edge and c in sup.components:
                    raise SceneError(f"loads[{i}].value", list(ld.value), f"imposes "
                                     f"{'xy'[c]} on edge {ld.edge!r}, which supports[{j}] "
                                     "already fixes")
            if (ld.edge, c) in driven:
                raise SceneError(f"loads[{i}].value", list(ld.value), f"imposes {'xy'[c]} on "
                                 f"edge {ld.edge!r}, as loads[{driven[ld.edge, c]}] does")
            driven[ld.edge, c] = i
        a, b = edge_ends(ld.edge, W, H)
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
        names = [f"edge {s.edge!r}" if s.edge else f"point {list(s.point)}" for s in supports]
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
    xl, yl = g.x_lines(), g.y_lines()
    tol = _tolerance(s)

    def on_relaxed(p):
        for (ra, ca), (rb, cb) in relaxed:
            if ra == rb:  # vertical side at x = xl[cb], rows span
                if abs(p[0] - xl[cb]) <= tol and yl[ra + 1] - tol <= p[1] <= yl[ra] + tol:
                    return (ra, ca), (rb, cb)
            elif abs(p[1] - yl[rb]) <= tol and xl[ca] - tol <= p[0] <= xl[ca + 1] + tol:
                return (ra, ca), (rb, cb)
        return None

    for i, ld in enumerate(s.loads):
        if ld.kind == "point" and (side := on_relaxed(ld.at)):
            raise SceneError(f"loads[{i}].at", list(ld.at), f"lies on the relaxed side between "
                             f"elements {list(side[0])} and {list(side[1])}: its twin nodes "
                             "separate there, so the load has no single node; move it off")
    for i, sup in enumerate(s.supports):
        if sup.point is not None and (side := on_relaxed(sup.point)):
            raise SceneError(f"supports[{i}].point", list(sup.point), "lies on the relaxed side "
                             f"between elements {list(side[0])} and {list(side[1])}")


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


def check_platens(s) -> None:
    """A platen's edge moves as one in its components, so none of its nodes (corners
    included) may be held in them otherwise; it is solved with the contact pairs or by
    superposition on a linear bonded model, not yet with crack growth or effective laws."""
    W, H = s.grid.extent
    tol = _tolerance(s)
    for i, ld in enumerate(s.loads):
        if ld.kind != "platen":
            continue
        key = f"loads[{i}]"
        if s.fracture is not None or s.cracks:
            raise SceneError(f"{key}.kind", ld.kind, "a platen is not solved with crack "
                             "growth ([fracture] or [[cracks]]) yet")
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
                if other.kind == "displacement" and other.edge in shared or \
                        other.kind == "platen" and other.edge in ADJACENT[ld.edge]:
                    raise SceneError(f"{key}.value", {"xy"[c]: ld.value[c]}, f"moves edge "
                                     f"{ld.edge!r} as one in {'xy'[c]}, but loads[{j}] "
                                     f"({other.kind} on edge {other.edge!r}) holds some of "
                                     "its nodes there")


def check_fracture(s) -> None:
    """Bonds only on solid inclusions; initial cracks inside the domain and not of zero
    length; with ``[fracture]``, something that can crack and a tip radius r, from
    ``tip_radius`` or G_F, smaller than the domain and not below the increment."""
    for i, inc in enumerate(s.inclusions):
        if inc.bond is not None and inc.material == VOID:
            raise SceneError(f"inclusions[{i}].bond", inc.bond, "a hole (material = 'void') "
                             "has no contour to bond")
    W, H = s.grid.extent
    tol = _tolerance(s)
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
    if f is None:
        return
    crackable = {name: m for name, m in s.materials.items() if m.crackable}
    if not crackable and all(inc.bond is None for inc in s.inclusions):
        raise SceneError("materials", sorted(s.materials), "nothing can crack under "
                         "[fracture]: no material has f_t and no inclusion has a bond")
    if f.tip_radius is None and not crackable:
        raise SceneError("fracture.tip_radius", MISSING_VALUE, "give it: only inclusion bonds "
                         "can crack here, and r is a material length")
    if f.tip_radius is None:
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
            r = f.radius(m)
            if r >= side:
                raise SceneError(f"materials.{name}.G_F", m.G_F, f"gives r = {r:.3g} m from "
                                 f"l_ch = E G_F / f_t^2 = {m.characteristic_length:.3g} m "
                                 f"({f.direction!r}), not smaller than the smaller side of the "
                                 f"domain ({side:g} m); give fracture.tip_radius")
            if r_min is None or r < r_min:
                r_min, where = r, f"material {name!r}, from G_F"
    if f.increment is not None and r_min is not None and f.increment > r_min:
        raise SceneError("fracture.increment", f.increment, f"is larger than the tip radius "
                         f"r = {r_min:.3g} m ({where}); the default is r/2")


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
            *(inc.material for inc in s.inclusions if inc.material != VOID)}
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
