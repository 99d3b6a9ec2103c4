"""Tables of a result: reaction resultants, the per-step table, the per-pair table, the
contact laws' residuals, the cracks and the load-displacement curve of a cracking run, and
the CSV files made from them."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..contact import STATE_NAMES
from ..model.loads import place_nodes


def holder_name(item, index: int) -> str:
    """The key of a support's (``supports[index]``) or a displacement or platen load's
    (``loads[index]``) reaction resultant: its edge, or ``pointK``, ``segmentK`` (a
    support's) or ``loadK`` (a load's on a segment or at a point)."""
    if item.edge is not None:
        return item.edge
    if hasattr(item, "fix"):
        return f"point{index}" if item.point is not None else f"segment{index}"
    return f"load{index}"


def reaction_resultants(scene, mesh, reactions) -> dict:
    """Sum of the reactions of each support, each displacement control and each platen
    (N), keyed by :func:`holder_name`. A DOF held twice counts for the first holder only,
    so the resultants add up to the total reaction."""
    claimed = np.zeros(len(reactions), dtype=bool)
    out: dict = {}
    holders = [(holder_name(s, i), place_nodes(mesh, s), s.components)
               for i, s in enumerate(scene.supports)]
    holders += [(holder_name(ld, i), place_nodes(mesh, ld), ld.components)
                for i, ld in enumerate(scene.loads) if ld.kind in ("displacement", "platen")]
    for name, nodes, comps in holders:
        total = out.setdefault(name, [0.0, 0.0])
        for c in comps:
            dofs = 2 * nodes + c
            dofs = dofs[~claimed[dofs]]
            claimed[dofs] = True
            total[c] += float(reactions[dofs].sum())
    return out


def driven_displacement(scene, factor) -> float:
    """The largest imposed displacement at a load factor (m), for load-displacement curves."""
    vals = [abs(v) * (1.0 if ld.constant else factor) for ld in scene.loads
            if ld.kind == "displacement" for v in ld.value if v is not None]
    return float(max(vals, default=0.0))


def driven_reaction(scene, resultants: dict) -> float | None:
    """The load a displacement-driven run carries (N): over the driven edges, the largest
    magnitude of an edge's reaction resultant in the components it drives; None when no
    edge is driven (load control)."""
    driven = [(holder_name(ld, i), ld.components) for i, ld in enumerate(scene.loads)
              if ld.kind == "displacement"]
    if not driven:
        return None
    return max(math.hypot(*(resultants[edge][c] for c in comps)) for edge, comps in driven)


def pair_table(result, step: int = -1) -> dict:
    """Per twin pair at a step (default the last): position, state, normal gap, slip,
    normal force (negative in compression) and tangential force."""
    if result.contact is None:
        return {}
    rec = result.steps[step].contact
    pairs = result.contact.pairs
    state = [("debonded " if d else "") + STATE_NAMES[s] for s, d in zip(rec.state, rec.debonded)]
    return {"x": pairs.points[:, 0], "y": pairs.points[:, 1], "state": state, "gap": rec.gap,
            "slip": rec.slip, "normal_force": rec.normal_force,
            "tangential_force": rec.tangential_force, "length": pairs.length}


def contact_quality(result, step: int = -1) -> dict:
    """How well the contact laws hold at a step on the twin pairs: compenetration,
    complementarity, Coulomb. A run without twin pairs (bonded, or cracking without contact
    or cohesive interfaces) has none: ``{}``, as :func:`pair_table` gives (the crack faces'
    contact is not reported here)."""
    if result.contact is None:
        return {}
    t = pair_table(result, step)
    pairs = result.contact.pairs
    gap, N, T = t["gap"], t["normal_force"], t["tangential_force"]
    closed = np.array([not s.endswith("open") for s in t["state"]], dtype=bool)
    contact = np.array([not s.startswith("bonded") for s in t["state"]], dtype=bool)
    scale_u = max(result.at_step(step).umax, 1e-300)
    # the scales the contact iterations judge by: the largest displacement, the largest
    # interface force
    scale_f = max(float(np.abs(N).max(initial=0.0)), float(np.abs(T).max(initial=0.0)), 1e-300)
    c = contact & closed
    excess = (np.abs(T) - pairs.friction * np.abs(N))[c].max(initial=0.0)
    # a slipping pair carries mu |N| exactly: short of it, it would stick
    slipping = np.array([s.endswith("slip") for s in t["state"]], dtype=bool)
    short = (pairs.friction * np.abs(N) - np.abs(T))[slipping].max(initial=0.0)
    return {
        "pairs": len(gap),
        "max_compenetration": float(max(0.0, -gap.min(initial=0.0))),
        "max_compenetration_relative": float(max(0.0, -gap.min(initial=0.0)) / scale_u),
        "max_tension_in_contact": float(max(0.0, N[contact].max(initial=0.0))),
        "max_gap_times_force_relative": float(np.abs(gap * N)[contact].max(initial=0.0)
                                              / (scale_u * scale_f)),
        "max_coulomb_excess": float(excess),
        "max_coulomb_excess_relative": float(excess / scale_f),
        "max_force_on_open_pairs": float(np.abs(N)[~closed].max(initial=0.0)),
        "max_slip_shortfall_relative": float(short / scale_f),
    }


def step_table(result) -> list:
    """Per load step: step, factor, iterations, pairs in each state (with contact), the
    cracks (a cracking run: ``increments`` made in the step, growing ``tips``, the
    ``smallest_d`` left in Pa, None where nothing was checked, and the count of
    ``elements_updated``), reaction resultants, the imposed displacement, the largest
    displacement, and the equilibrium ``residual`` of the step's field
    (:mod:`decm_fast.analysis.equilibrium`)."""
    cracks = result.run.cracks
    rows = []
    for k, st in enumerate(result.steps):
        res = result.at_step(k)
        row = {"step": st.step, "factor": st.factor, "iterations": st.iterations,
               "residual": None if st.equilibrium is None else st.equilibrium.residual}
        if st.contact is not None:
            row["counts"] = st.contact.counts
        if cracks is not None:
            cs = cracks.history.steps[k]
            row.update(increments=cs.increments, tips=cs.tips,
                       smallest_d=float(cs.smallest_d) if math.isfinite(cs.smallest_d)
                       else None, elements_updated=len(cs.elements))
        row.update(reactions=res.reaction_resultants(),
                   driven=driven_displacement(result.scene, st.factor), umax=res.umax)
        rows.append(row)
    return rows


def write_step_csv(rows: list, path: Path) -> None:
    """``steps.csv``: the load-displacement curve."""
    edges = list(rows[0]["reactions"]) if rows else []
    states = list(rows[0].get("counts", {})) if rows else []
    cracks = [c for c in CRACK_COLUMNS if rows and c in rows[0]]
    head = ["step", "factor", "imposed_displacement", "umax", "iterations", "residual"]
    head += [f"R{c}_{e}" for e in edges for c in "xy"] + [f"n_{s}" for s in states] + cracks
    out = [",".join(head)]
    for r in rows:
        vals = [r["step"], r["factor"], r["driven"], r["umax"], r["iterations"], r["residual"]]
        vals += [r["reactions"][e][c] for e in edges for c in (0, 1)]
        vals += [r["counts"][s] for s in states] + [r[c] for c in cracks]
        out.append(",".join(_csv(v) for v in vals))
    path.write_text("\n".join(out) + "\n")


CRACK_COLUMNS = ("increments", "tips", "smallest_d", "elements_updated")


def _csv(v) -> str:
    if v is None:
        return ""
    return f"{v:.10g}" if isinstance(v, float) else str(v)


def write_pair_csv(table: dict, path: Path) -> None:
    """``pairs.csv``: every pair at the last step."""
    keys = ["x", "y", "state", "gap", "slip", "normal_force", "tangential_force", "length"]
    out = [",".join(keys)]
    for i in range(len(table["x"])):
        out.append(",".join(table[k][i] if k == "state" else f"{table[k][i]:.10g}"
                            for k in keys))
    path.write_text("\n".join(out) + "\n")


# ---------------------------------------------------------------------------------------------
# cracks


@dataclass(frozen=True, eq=False)
class CrackTip:
    """One branch of a crack at a load step: its index among the crack's branches, its
    ``path`` (K, 2) from the seed end it grows from to the tip, the load step each vertex
    of the path was added in (``steps``, (K,); the first is the seed's) and its ``state``
    (``"growing"``, or why it stopped: ``"boundary"``)."""

    branch: int
    path: np.ndarray
    steps: np.ndarray
    state: str

    @property
    def position(self) -> np.ndarray:
        """(2,) where the tip is."""
        return self.path[-1]

    @property
    def vertices(self) -> int:
        """The vertices the branch has grown by: one per increment, or several for an
        increment along a contour."""
        return len(self.path) - 1


@dataclass(frozen=True, eq=False)
class CrackRecord:
    """One crack at a load step: its ``index`` in the run (as in the history of increments),
    ``origin`` (``"initial"`` or ``"nucleation"``), the load step it was ``born`` in (0 for
    an initial crack), its ``seed`` segment (2, 2), one :class:`CrackTip` per branch and its
    total ``length`` (m)."""

    index: int
    origin: str
    born: int
    seed: np.ndarray
    tips: tuple
    length: float

    @property
    def branches(self) -> int:
        return len(self.tips)

    @property
    def paths(self) -> tuple:
        """The paths of the branches that grew, (K, 2) each, from the seed end on."""
        return tuple(t.path for t in self.tips if t.vertices)

    @property
    def birth(self) -> np.ndarray:
        """Where the crack was born: the middle of its seed."""
        return self.seed.mean(axis=0)

    def as_dict(self) -> dict:
        """The crack as ``summary.json`` shows it."""
        return {"index": self.index, "origin": self.origin, "born": self.born,
                "seed": self.seed.tolist(), "branches": self.branches, "length": self.length,
                "tips": [{"branch": t.branch, "position": t.position.tolist(), "state": t.state,
                          "vertices": t.vertices} for t in self.tips]}


def vertex_steps(cracks) -> tuple[list, dict]:
    """The load step of every crack vertex: per crack the step its seed appeared in (0 for
    an initial crack, from the history of increments), and per (crack, branch) the step of
    each vertex a growth added (``Branch.points[2:]``, as the branch recorded them)."""
    seed = [0] * len(cracks.cracks)
    for inc in cracks.history.increments:
        if inc.branch < 0:  # the nucleation that created the crack
            seed[inc.crack] = inc.step
    grown = {(ci, bi): list(br.steps) for ci, c in enumerate(cracks.cracks)
             for bi, br in enumerate(c.branches)}
    return seed, grown


def crack_records(result) -> list:
    """The cracks as they stood at the result's load step: a :class:`CrackRecord` each,
    those born later left out; empty for a run without cracks."""
    cracks = result.run.cracks
    if cracks is None:
        return []
    upto = result.load_step.step
    seed_step, grown = vertex_steps(cracks)
    out = []
    for ci, crack in enumerate(cracks.cracks):
        if seed_step[ci] > upto:
            continue
        tips = []
        for bi, br in enumerate(crack.branches):
            added = [s for s in grown[ci, bi] if s <= upto]  # steps only increase
            whole = len(added) == len(br.points) - 2
            tips.append(CrackTip(bi, br.path()[1:2 + len(added)],
                                 np.array([seed_step[ci]] + added, dtype=np.int64),
                                 br.stopped if br.stopped and whole else "growing"))
        length = float(np.linalg.norm(crack.seed[1] - crack.seed[0])) + sum(
            float(np.linalg.norm(np.diff(t.path, axis=0), axis=1).sum()) for t in tips)
        out.append(CrackRecord(ci, crack.origin, crack.born, np.array(crack.seed, dtype=float),
                               tuple(tips), length))
    return out


@dataclass(frozen=True)
class LoadCurve:
    """The load-displacement curve, one point per load step (and per crack onset, with
    ``onsets``). Displacement control (``control = "displacement"``): ``displacement`` the
    control's (m) and ``load`` the reaction the driven boundary carries (N,
    :func:`driven_reaction`). Load control: the largest nodal displacement (m) and the
    load factor. ``step`` the load step of each point, ``onset`` whether a point is a crack
    onset between two steps, ``dissipated`` the energy the cohesive faces have dissipated
    by then (J; zero without cohesive faces, an onset's the step's before)."""

    control: str
    step: np.ndarray
    displacement: np.ndarray
    load: np.ndarray
    onset: np.ndarray
    dissipated: np.ndarray

    @property
    def peak(self) -> int:
        """The index of the largest load (-1 for an empty curve)."""
        return int(np.argmax(self.load)) if len(self.load) else -1


def load_curve(result, rows: list | None = None, onsets: bool = False) -> LoadCurve:
    """The run's :class:`LoadCurve` at the scene's control.

    ``onsets``: in a cracking run under displacement control, each step's onset
    (:func:`onset_point`) too, before its step's point (``onset`` marks them): the cracks
    begin to change there, between two steps, where the load is the largest of that
    stretch, so that the curve's peak is the model's and not the step's before it."""
    curve = _step_curve(result, rows)
    cracks = result.run.cracks
    if not onsets or cracks is None or curve.control != "displacement" or \
            not cracks.onsets:
        return curve
    extra = [onset_point(result, o) for o in cracks.onsets]
    at = np.concatenate([curve.step, [o["step"] - 0.5 for o in extra]])
    order = np.argsort(at, kind="stable")
    x = np.concatenate([curve.displacement, [o["displacement"] for o in extra]])[order]
    y = np.abs(np.concatenate([curve.load, [o["reaction"] for o in extra]]))[order]
    step = np.concatenate([curve.step, [o["step"] for o in extra]])[order]
    onset = np.concatenate([np.zeros(len(curve.step), dtype=bool),
                            np.ones(len(extra), dtype=bool)])[order]
    # an onset comes before its step: what the faces dissipated by the step before
    before = np.concatenate([[0.0], curve.dissipated])
    index = {int(s): k for k, s in enumerate(curve.step)}
    spent = np.concatenate([curve.dissipated, [before[index.get(int(o["step"]), 0)]
                                               for o in extra]])[order]
    return LoadCurve("displacement", step, x, y, onset, spent)


def _step_curve(result, rows: list | None) -> LoadCurve:
    rows = result.step_table() if rows is None else rows
    scene = result.scene
    if any(ld.kind == "displacement" for ld in scene.loads):
        control = "displacement"
        x = [r["driven"] for r in rows]
        y = [driven_reaction(scene, r["reactions"]) for r in rows]
    else:
        control = "load"
        x = [r["umax"] for r in rows]
        y = [r["factor"] for r in rows]
    step = np.array([r["step"] for r in rows])
    cracks = result.run.cracks
    by_step = {} if cracks is None else {c.step: c.dissipated for c in cracks.cohesive}
    spent = np.array([by_step.get(int(s), 0.0) for s in step], dtype=float)
    return LoadCurve(control, step, np.array(x, dtype=float),
                     np.abs(np.array(y, dtype=float)), np.zeros(len(step), dtype=bool), spent)


def onset_point(result, onset) -> dict:
    """Where a load step's cracks began to change (:class:`~decm_fast.analysis.cracking.
    Onset`): step, load factor, the driven reaction then (N, None under load control) and
    the displacement (imposed, or under load control the largest nodal one, m)."""
    scene, model = result.scene, onset.model
    reaction = None
    displacement = float(np.sqrt((onset.u.reshape(-1, 2) ** 2).sum(1)).max())
    if any(ld.kind == "displacement" for ld in scene.loads):
        r = model.reactions(onset.u, model.loads(onset.factor), tables=onset.tables)
        r[~model.fixed] = 0.0
        reaction = driven_reaction(scene, reaction_resultants(scene, model.mesh, r))
        displacement = driven_displacement(scene, onset.factor)
    return {"step": onset.step, "factor": float(onset.factor), "reaction": reaction,
            "displacement": displacement}


def crack_summary(result, rows: list | None = None) -> dict:
    """The ``cracks`` section of ``summary.json``: the cracks, increments, tip radius,
    increment length, direction rule, the peak load and the displacement at it (step, factor,
    reaction and displacement as in :func:`onset_point`) and the onsets.

    The peak is the largest load over the load steps and the onsets: a crack starts between
    two steps, at its onset, so in displacement control the onset's load exceeds both steps'
    (under load control the run ends at its onset, the peak)."""
    cracks = result.run.cracks
    curve = load_curve(result, rows)
    k = curve.peak
    peak = {"step": int(curve.step[k]), "factor": float(result.steps[k].factor),
            "reaction": float(curve.load[k]) if curve.control == "displacement"
            else None, "displacement": float(curve.displacement[k])}
    onsets = [onset_point(result, o) for o in cracks.onsets]
    key = "reaction" if curve.control == "displacement" else "factor"
    for o in onsets:
        if abs(o[key]) > abs(peak[key]):
            peak = o
    records = result.cracks
    return {"count": len(records), "increments": len(cracks.history.increments),
            "tip_radius": cracks.radius, "increment_length": cracks.increment,
            "rule": cracks.rule, "control": curve.control, "peak": peak,
            "onsets": onsets, "cracks": [r.as_dict() for r in records]}


def write_crack_csv(records: list, path: Path) -> None:
    """``cracks.csv``: per crack its seed (branch -1, vertices 0 and 1), then the path of
    every branch that grew (vertex 0 is the seed end it grew from), with the load step each
    vertex was added in (0 for an initial crack's seed)."""
    out = ["crack,branch,vertex,x,y,step"]
    for rec in records:
        lines = [(-1, rec.seed, (rec.born, rec.born))]
        lines += [(t.branch, t.path, t.steps) for t in rec.tips if t.vertices]
        for branch, pts, steps in lines:
            for v, (p, s) in enumerate(zip(pts, steps)):
                out.append(f"{rec.index},{branch},{v},{p[0]:.10g},{p[1]:.10g},{s}")
    path.write_text("\n".join(out) + "\n")
