"""Cross-checks of a whole scene, made when it is built: names, indices, sizes and the
inclusions' geometry here; the boundary conditions in :mod:`.boundary_checks`; crack
propagation, dynamics and the solver options in :mod:`.analysis_checks`. Each failure is a
:class:`~.values.SceneError` naming its key."""

from __future__ import annotations

import numpy as np

from .analysis_checks import check_crack_scope, check_dynamics, check_fracture, check_solver
from .boundary_checks import check_interfaces, check_loads, check_platens, check_supports
from .domain import void_elements
from .geometry import (
    contours_share_edge,
    next_vertices,
    points_in_polygon,
    polygons_overlap,
    signed_area,
)
from .values import VOID, SceneError, indices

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
    check_void(s)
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
    check_solver(s)
    check_crack_scope(s)
    check_control(s)


def check_materials(s) -> None:
    """Materials exist, 'void' is reserved (no entry of that name), every material name used
    is defined or 'void' (an absent element)."""
    g = s.grid
    if not s.materials:
        raise SceneError("materials", {}, "define at least one material")
    if VOID in s.materials:
        raise SceneError(f"materials.{VOID}", s.materials[VOID],
                         "the name 'void' is reserved for holes and absent elements")
    known_material(s, "elements.material", s.elements.material, allow_void=True)
    for i, ov in enumerate(s.elements.override):
        key = f"elements.override[{i}]"
        known_material(s, f"{key}.material", ov.material, allow_void=True)
        indices(f"{key}.rows", ov.rows, g.rows)
        indices(f"{key}.cols", ov.cols, g.cols)
    for i, inc in enumerate(s.inclusions):
        known_material(s, f"inclusions[{i}].material", inc.material, allow_void=True)


def known_material(s, key, name, allow_void=False) -> None:
    """``name`` is a defined material (or 'void', for a hole, when ``allow_void``)."""
    if name == VOID and allow_void:
        return
    if name not in s.materials:
        raise SceneError(key, name, "unknown material; defined: "
                         + ", ".join(repr(m) for m in s.materials))


def check_void(s) -> None:
    """Void elements (absent ones) leave one piece of material, connected through element
    sides, and hold no inclusion; the analyses that do not model them yet refuse them (an
    interface's side next to a void element is free boundary: it joins nothing)."""
    void = void_elements(s)
    if not void.any():
        return
    g = s.grid
    # the last override that makes elements void, else the default material
    named = [i for i, ov in enumerate(s.elements.override) if ov.material == VOID]
    key = f"elements.override[{named[-1]}].material" if named else "elements.material"
    if void.all():
        raise SceneError(key, VOID, "makes every element void: nothing is left to model")
    # one piece through sides: a piece joined to the rest at a corner point only, or not at
    # all, would float (a singular stiffness); each piece its own supports is not offered
    solid = ~void
    seen = np.zeros_like(solid)
    todo = [tuple(int(v) for v in np.argwhere(solid)[0])]
    seen[todo[0]] = True
    while todo:  # at most rows x cols elements are visited once each
        r, c = todo.pop()
        for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            if 0 <= rr < g.rows and 0 <= cc < g.cols and solid[rr, cc] and not seen[rr, cc]:
                seen[rr, cc] = True
                todo.append((rr, cc))
    if (solid & ~seen).any():
        r, c = (int(v) for v in np.argwhere(solid & ~seen)[0])
        raise SceneError(key, VOID, f"splits the elements into pieces not joined through "
                         f"sides (element [{r}, {c}] is cut off from the element "
                         f"{[int(v) for v in np.argwhere(solid)[0]]}); one connected piece "
                         "is modelled")
    for i, inc in enumerate(s.inclusions):
        if inc.elements != "all":
            for r, c in inc.elements:
                if 0 <= r < g.rows and 0 <= c < g.cols and void[r, c]:
                    raise SceneError(f"inclusions[{i}].elements", [list(e) for e in
                                                                   inc.elements],
                                     f"element [{r}, {c}] is void (absent): it holds no "
                                     "inclusion")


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
    void = void_elements(s)
    for i, inc in enumerate(s.inclusions):
        key = f"inclusions[{i}]"
        if inc.elements == "all":  # every element that exists
            targets = [(r, c) for r in range(g.rows) for c in range(g.cols) if not void[r, c]]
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
    size), the inclusions of each element (:func:`check_containment`) do not overlap, no
    two of its holes share a stretch of contour, and its voids leave it some material."""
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
                # two holes side by side: the mesher found the points of the shared
                # stretch in no triangle (a RuntimeError from inside)
                if ia.material == VOID and ib.material == VOID and contours_share_edge(
                        ia.contour(s.mesh.inclusion_size), ib.contour(s.mesh.inclusion_size)):
                    raise SceneError(f"inclusions[{idx[b]}]", ib.summary(),
                                     f"is a hole sharing a stretch of its contour with the "
                                     f"hole inclusions[{idx[a]}] in element [{r}, {c}]: the "
                                     "points there would face nothing; make the two holes "
                                     "one polygon, or keep them apart")


def inclusions_overlap(ia, ib, target: float) -> bool:
    """Whether two inclusions share area (touching at points or along edges is allowed)."""
    pa, pb = ia.contour(target), ib.contour(target)
    if polygons_overlap(pa, pb):
        return True
    # coincident contours neither cross nor have vertices strictly inside: test interiors
    qa, qb = ia.inner_point(pa), ib.inner_point(pb)
    return bool(points_in_polygon(qa[None], pb, strict=True)[0]
                or points_in_polygon(qb[None], pa, strict=True)[0])


def check_control(s) -> None:
    """``[steps] control`` (the opening control) advances the jumps of softening pairs: the
    softening joints of every relaxed side, and in a cracking run the cohesive crack faces
    beside them. It needs such pairs from the first step (free faces carry nothing to
    advance), and no effective laws: their secant iterations go around the pair solves and
    follow the scene's own control only. (Softening joints are refused before this in a
    dynamic run.)"""
    c = s.steps.control
    if c is None:
        return
    specs = set(s.relaxed_sides().values())
    cracking = s.fracture is not None or bool(s.cracks)
    if specs and not all(sp.softens for sp in specs):
        raise SceneError("steps.control.kind", c.kind, "advances the jumps of softening "
                         "pairs: every relaxed side needs cohesive interfaces with G_F")
    if cracking and (s.fracture is None or not s.fracture.cohesive):
        raise SceneError("steps.control.kind", c.kind, "advances the jumps of softening "
                         "pairs: a run with cracks needs cohesive faces ([fracture] faces = "
                         "\"cohesive\"); free faces carry nothing to advance")
    if not specs and not (cracking and s.cracks):
        raise SceneError("steps.control.kind", c.kind, "advances the jumps of softening "
                         "pairs, and the scene has none at its first step: give cohesive "
                         "interfaces with G_F, or an initial crack ([[cracks]]) with cohesive "
                         "faces")
    if s.effective_laws:
        raise SceneError("steps.control.kind", c.kind, "is not built with effective laws "
                         f"(materials.{s.effective_laws[0]}.law): leave one of them out")
