"""Tables of a result: reaction resultants, the per-step table, the per-pair table, the
contact laws' residuals, and the CSV files made from them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..contact import STATE_NAMES


def reaction_resultants(scene, mesh, reactions) -> dict:
    """Sum of the reactions of each support and each displacement-driven edge (N), keyed by
    edge or ``pointK``. A DOF held twice counts for the first holder only, so the resultants
    add up to the total reaction."""
    claimed = np.zeros(len(reactions), dtype=bool)
    out: dict = {}
    holders = [(f"point{i}" if s.point is not None else s.edge,
                np.array([mesh.hard_nodes[tuple(s.point)]]) if s.point is not None
                else mesh.edge_nodes[s.edge], s.components) for i, s in enumerate(scene.supports)]
    holders += [(ld.edge, mesh.edge_nodes[ld.edge], ld.components) for ld in scene.loads
                if ld.kind == "displacement"]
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
    """How well the contact laws hold at a step: compenetration, complementarity, Coulomb."""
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
    }


def step_table(result) -> list:
    """Per load step: step, factor, iterations, pairs in each state (with contact),
    reaction resultants, the imposed displacement and the largest displacement."""
    rows = []
    for k, st in enumerate(result.steps):
        res = result.at_step(k)
        row = {"step": st.step, "factor": st.factor, "iterations": st.iterations}
        if st.contact is not None:
            row["counts"] = st.contact.counts
        row.update(reactions=res.reaction_resultants(),
                   driven=driven_displacement(result.scene, st.factor), umax=res.umax)
        rows.append(row)
    return rows


def write_step_csv(rows: list, path: Path) -> None:
    """``steps.csv``: the load-displacement curve."""
    edges = list(rows[0]["reactions"]) if rows else []
    states = list(rows[0].get("counts", {})) if rows else []
    head = ["step", "factor", "imposed_displacement", "umax", "iterations"]
    head += [f"R{c}_{e}" for e in edges for c in "xy"] + [f"n_{s}" for s in states]
    out = [",".join(head)]
    for r in rows:
        vals = [r["step"], r["factor"], r["driven"], r["umax"], r["iterations"]]
        vals += [r["reactions"][e][c] for e in edges for c in (0, 1)]
        vals += [r["counts"][s] for s in states]
        out.append(",".join(f"{v:.10g}" if isinstance(v, float) else str(v) for v in vals))
    path.write_text("\n".join(out) + "\n")


def write_pair_csv(table: dict, path: Path) -> None:
    """``pairs.csv``: every pair at the last step."""
    keys = ["x", "y", "state", "gap", "slip", "normal_force", "tangential_force", "length"]
    out = [",".join(keys)]
    for i in range(len(table["x"])):
        out.append(",".join(table[k][i] if k == "state" else f"{table[k][i]:.10g}"
                            for k in keys))
    path.write_text("\n".join(out) + "\n")
