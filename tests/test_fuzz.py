"""Fuzzed scenes: seeded mutations of the shipped scenes, as a new user's typos and extremes
would make them. Each must be refused with a SceneError naming a key, or run to the end
with finite outputs, or end in one of the library's own errors (ConvergenceError,
SingularMatrixError, SweepPatternError: the CLI's exit 3). Nothing else: no other exception,
no crash of the process, no NaN written.

The mutations (``mutate``): a key deleted; a value replaced by another type (a string, a
list, a table, a boolean), by an extreme number (NaN, +-inf, 1e308, 1e-308, -0.0, 0, -1,
10**9) or by a degenerate one (a list with one element more or less, an empty list); a
number scaled by 10^-12 to 10^12; an entry of an array of tables (a support, a load, an
inclusion) repeated; an inclusion moved or reshaped to a geometric edge case
(``degenerate``: tangent to a side or to a half copy of itself, a needle ellipse, or a
circle made a hexagon and that made degenerate by ``degenerate_polygon``: a repeated or
collinear vertex, a bow-tie, a flattened polygon, a vertex on an edge it does not end, an
edge doubled back on itself). The cases are the same at every
run (``DECM_FUZZ_SEED``, default 0; ``DECM_FUZZ_CASES``, default 300). The scenes that
validate are solved in one child process, so that a crash
(a segmentation fault in a C library) fails this test instead of the suite; only those of
at most ``SOLVE_NODES`` estimated nodes and without cracks are solved, to keep the suite
short. A crash found goes into ``tests/malformed/`` as its own case.
"""

from __future__ import annotations

import copy
import math
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np

import decm_fast as d
from decm_fast.scene.checks import node_estimate

try:  # Python 3.11 on
    import tomllib
except ImportError:  # pragma: no cover - older Pythons, as decm_fast.scene.toml does
    import tomli as tomllib

SCENES = sorted((Path(__file__).parent.parent / "scenes").glob("*.toml"))
SEED = int(os.environ.get("DECM_FUZZ_SEED", "0"))
CASES = int(os.environ.get("DECM_FUZZ_CASES", "300"))
SOLVE_NODES = 20000
EXTREMES = [math.nan, math.inf, -math.inf, 1e308, 1e-308, -0.0, 0, -1, 10**9, 0.5]
OTHERS = ["x", [], {}, True, [1.0], [1.0, 2.0, 3.0], None]


def leaves(data, path=()):
    """Every (path, value) of a TOML document, tables and arrays included."""
    yield path, data
    if isinstance(data, dict):
        for k, v in data.items():
            yield from leaves(v, (*path, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from leaves(v, (*path, i))


def mutate(data: dict, rng) -> tuple[dict, str]:
    """One mutation of the document ``data``: (the mutated copy, what was done)."""
    out = copy.deepcopy(data)
    spots = [p for p, _ in leaves(out) if p]
    path = spots[rng.integers(len(spots))]
    parent = out
    for k in path[:-1]:
        parent = parent[k]
    key, old = path[-1], parent[path[-1]]
    kind = rng.integers(7)
    if kind == 6:
        geometric = [(p, v) for p, v in leaves(out) if isinstance(v, dict)
                     and ("radius" in v or "vertices" in v or "semi_axes" in v)]
        if geometric:
            where, inc = geometric[rng.integers(len(geometric))]
            return out, f"{where}: " + degenerate(inc, out, where, rng)
    if kind == 0 and isinstance(parent, dict):
        del parent[key]
        return out, f"deleted {path}"
    if kind == 4 and isinstance(old, (int, float)) and not isinstance(old, bool):
        new = old * 10.0 ** int(rng.integers(-12, 13))  # a unit slip, or worse
        parent[key] = new
        return out, f"{path} = {new!r} (scaled)"
    if kind == 5 and isinstance(parent, list) and isinstance(old, dict):
        parent.append(copy.deepcopy(old))  # the same entry twice
        return out, f"{path} repeated"
    if kind == 1 or not isinstance(old, (int, float, list)):
        new = OTHERS[rng.integers(len(OTHERS))]
        if new is None:
            new = EXTREMES[rng.integers(len(EXTREMES))]
    elif isinstance(old, list):
        new = old[:-1] if old and rng.integers(2) else [*old, old[0] if old else 1.0]
    else:
        new = EXTREMES[rng.integers(len(EXTREMES))]
    parent[key] = copy.deepcopy(new)
    return out, f"{path} = {new!r}"


def degenerate(inc: dict, doc: dict, where: tuple, rng) -> str:
    """Move or reshape the inclusion ``inc`` (in place) to a geometric edge case: tangent
    to a side or to a copy of itself, centred on a side, a circle made a hexagon and that
    made degenerate, one of the polygon cases of :func:`degenerate_polygon`, an axis a
    millionth of the other. Returns what was done."""
    k = int(rng.integers(5))
    if "radius" in inc and isinstance(inc.get("center"), list) and len(inc["center"]) == 2:
        (x, y), r = inc["center"], inc["radius"]
        if not all(isinstance(v, (int, float)) for v in (x, y, r)):
            return "left as it was"
        if k == 0:
            inc["radius"] = x  # tangent to the left side
            return f"radius = {x!r} (tangent to the left side)"
        if k == 1:
            inc["center"] = [0.0, y]  # centred on the side
            return "centre on the left side"
        if k == 2:
            inc["radius"] = min(x, y)
            return f"radius = {min(x, y)!r} (tangent to the nearer side)"
        if k == 4:  # no shipped scene has a polygon: the circle becomes one
            hexagon(inc)
            return "a hexagon, " + degenerate_polygon(inc["vertices"],
                                                       int(rng.integers(POLYGON_CASES)))
        twin = copy.deepcopy(inc)
        twin["center"], twin["radius"] = [x + 1.5 * r, y], r / 2  # a half copy touching it
        parent = doc
        for key in where[:-1]:
            parent = parent[key]
        if isinstance(parent, list):
            parent.append(twin)
        return "a tangent half-size copy beside it"
    if "vertices" in inc and isinstance(inc["vertices"], list) and len(inc["vertices"]) >= 3:
        v = inc["vertices"]
        if not all(isinstance(p, list) and len(p) == 2 for p in v):
            return "left as it was"
        return degenerate_polygon(v, int(rng.integers(POLYGON_CASES)))
    if "semi_axes" in inc and isinstance(inc["semi_axes"], list) and len(inc["semi_axes"]) == 2:
        a = inc["semi_axes"][0]
        if isinstance(a, (int, float)):
            inc["semi_axes"][1] = a * 1e-6
        return "one axis a millionth of the other"
    return "left as it was"


def hexagon(inc: dict) -> None:
    """Make the circle ``inc`` (in place) the regular hexagon inscribed in it."""
    (x, y), r = inc.pop("center"), inc.pop("radius")
    inc["shape"] = "polygon"
    inc["vertices"] = [[x + r * math.cos(math.pi * i / 3), y + r * math.sin(math.pi * i / 3)]
                       for i in range(6)]


POLYGON_CASES = 6
DYADIC = 2.0**20  # 1 / the grid step (m) the vertex on an edge snaps the polygon to


def degenerate_polygon(v: list, k: int) -> str:
    """Case ``k`` of the degenerate polygons, made of the vertices ``v`` (in place): a vertex
    repeated, a vertex mid-edge (collinear with its neighbours), two vertices swapped (a
    bow-tie), the polygon flattened to a line, a vertex moved onto an edge it does not end
    (the polygon touches itself: Triangle crashed the process on one), or a spike out and
    back along an edge (collinear consecutive vertices, a spike of no area). Returns what
    was done."""
    numeric = all(isinstance(c, (int, float)) for p in v for c in p)
    if k == 0:
        v.insert(1, list(v[0]))  # a vertex twice
        return "a vertex repeated"
    if k == 1:
        a, b = v[0], v[1]
        if numeric:
            v.insert(1, [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2])  # collinear
        return "a vertex mid-edge"
    if k == 2:
        v[0], v[1] = v[1], v[0]  # crossing edges
        return "two vertices swapped (a bow-tie)"
    if k == 3:
        y0 = v[0][1]
        for p in v:
            p[1] = y0
        return "flattened to a line"
    if not numeric or (k == 4 and len(v) < 4):
        return "left as it was"
    if k == 4:
        # on a dyadic grid the midpoint is exact: on the edge to Triangle's exact predicates
        # too, not a rounding off it (which crosses the edge, or meshes)
        for p in v:
            p[:] = [round(c * DYADIC) / DYADIC for c in p]
        a, b = v[2], v[3]  # an edge vertex 0 does not end
        v[0] = [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2]
        return "vertex 0 moved onto the edge from vertex 2 to vertex 3"
    a, b = v[0], v[1]
    v.insert(1, [a[0] + 0.5 * (b[0] - a[0]), a[1] + 0.5 * (b[1] - a[1])])
    v.insert(2, [a[0] + 0.25 * (b[0] - a[0]), a[1] + 0.25 * (b[1] - a[1])])
    return "the first edge doubled back on itself (a spike of no area)"


def cases() -> list:
    rng = np.random.default_rng(SEED)
    docs = [(p.stem, tomllib.loads(p.read_text())) for p in SCENES]
    out = []
    for _ in range(CASES):
        name, doc = docs[rng.integers(len(docs))]
        mutated, what = mutate(doc, rng)
        out.append((name, what, mutated))
    return out


DRIVER = r"""
import math, pickle, sys, json
import numpy as np
import decm_fast as d
from decm_fast.output.result import strict

LIBRARY = (d.ConvergenceError, d.SingularMatrixError, d.SweepPatternError, d.SceneError)
todo = pickle.load(open(sys.argv[1], "rb"))
for k, (label, scene) in enumerate(todo):
    print("start", k, flush=True)
    try:
        if scene.dynamics is not None:  # a valid long run is refused, as its own cap would
            from dataclasses import replace
            scene = replace(scene, dynamics=replace(scene.dynamics, max_steps=5000))
        res = d.solve(scene)
        summary = json.dumps(strict(res.summary()), allow_nan=False)
        ok = np.isfinite(res.u).all() and np.isfinite(res.stress).all()
        print("done", k, "ok" if ok else "BUG: non-finite field", flush=True)
    except LIBRARY as e:
        print("done", k, "refused", type(e).__name__, flush=True)
    except Exception as e:
        print("done", k, "BUG:", type(e).__name__, str(e)[:200].replace("\n", " "), flush=True)
"""


def solve_in_child(tmp_path, to_solve: list) -> list:
    """Solve the ``(label, scene)`` pairs in one child process; the ``done`` lines it
    printed, one per scene. A crash of the child fails the test, naming the scene."""
    todo = tmp_path / "todo.pkl"
    todo.write_bytes(pickle.dumps(to_solve))
    script = tmp_path / "driver.py"
    script.write_text(DRIVER)
    p = subprocess.run([sys.executable, "-X", "faulthandler", str(script), str(todo)],
                       capture_output=True, text=True, timeout=400)
    lines = p.stdout.splitlines()
    started = [int(x.split()[1]) for x in lines if x.startswith("start")]
    if p.returncode != 0:
        k = started[-1] if started else None
        raise AssertionError(f"the child died (exit {p.returncode}) on "
                             f"{to_solve[k][0] if k is not None else '?'}:\n{p.stderr[-2000:]}")
    done = [x for x in lines if x.startswith("done")]
    assert len(done) == len(to_solve)
    bugs = [f"{to_solve[int(x.split()[1])][0]}: {x}" for x in done if "BUG" in x]
    assert not bugs, "\n".join(bugs)
    return done


def test_fuzzed_scenes_are_refused_or_run(tmp_path):
    outcomes = {"refused": 0, "valid": 0}
    bugs, to_solve = [], []
    for name, what, doc in cases():
        label = f"{name}: {what}"
        try:
            scene = d.scene_from_dict(doc, name=name)
        except d.SceneError as e:
            outcomes["refused"] += 1
            assert " = " in str(e), f"{label}: the error names no key: {e}"
            continue
        except Exception as e:  # anything else is a bug of the validation
            bugs.append(f"{label}: {type(e).__name__}: {e}")
            continue
        outcomes["valid"] += 1
        if scene.fracture is None and not scene.cracks and sum(node_estimate(scene)) \
                <= SOLVE_NODES:
            to_solve.append((label, scene))
    assert not bugs, "\n".join(bugs)
    done = solve_in_child(tmp_path, to_solve)
    ran = sum("refused" not in x for x in done)
    print(f"fuzz seed {SEED}: {CASES} cases, {outcomes['refused']} refused, "
          f"{outcomes['valid']} valid, {len(to_solve)} solved in the child ({ran} to the end, "
          f"{len(done) - ran} refused by the run), no bug")
    # the mix is what it was meant to be: most cases refused, some valid, some solved
    assert outcomes["refused"] > CASES // 3 and outcomes["valid"] > 10 and len(to_solve) > 5


def test_each_degenerate_polygon_is_refused_or_meshed(tmp_path):
    """Every case of :func:`degenerate_polygon`, made of the inclusions of the demo scene
    made hexagons: refused naming the inclusion's vertices, or meshed and solved in the
    child (a crash there fails the test). The vertex moved onto an edge crashed the process
    inside Triangle before it was refused."""
    path = next(p for p in SCENES if p.stem == "paper_3x3_inclusions")
    refused, to_solve = {}, []
    for k in range(POLYGON_CASES):
        doc = tomllib.loads(path.read_text())
        hexagon(doc["inclusions"][0])
        what = degenerate_polygon(doc["inclusions"][0]["vertices"], k)
        try:
            scene = d.scene_from_dict(doc, name=path.stem)
        except d.SceneError as e:
            assert e.key == "inclusions[0].vertices", f"{what}: {e}"
            refused[what] = e.message
            continue
        to_solve.append((what, scene))
    done = solve_in_child(tmp_path, to_solve)
    assert all("ok" in x for x in done), done
    assert "vertex 0 moved onto the edge from vertex 2 to vertex 3" in refused, refused
    assert "lies on the edge" in refused["vertex 0 moved onto the edge from vertex 2 to vertex 3"]
    assert {"a vertex repeated", "two vertices swapped (a bow-tie)", "flattened to a line",
            "the first edge doubled back on itself (a spike of no area)"} <= set(refused)
    assert [what for what, _ in to_solve] == ["a vertex mid-edge"]
