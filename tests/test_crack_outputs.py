"""The outputs of a cracking run: crack paths and records, the per-step table, the summary,
``cracks.csv``, the figures and the per-step ParaView files on each step's own mesh.

One run of the notched strip of test_cracking (pulled in displacement control, the notch
tip at (0.02, 0.1); the crack cuts through to the right edge in one load step)."""

import csv
import json

import meshio
import numpy as np
import pytest
from test_cracking import strip

import decm_fast as d

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
NOTCH_TIP = (0.02, 0.1)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    res = d.solve(strip("pole", nucleation=False))
    out = tmp_path_factory.mktemp("crack_outputs") / "out"
    written = res.write(out)
    return res, out, written


def cut_step(res) -> int:
    """The index of the load step in which the crack grew."""
    (k,) = {i.step for i in res.run.cracks.history.increments}
    return k - 1


def test_crack_paths_run_from_the_notch_tip_to_the_right_edge(run):
    res, _, _ = run
    (path,) = res.crack_paths()
    assert path.shape[1] == 2 and len(path) == len(res.run.cracks.history.increments) + 1
    assert path[0] == pytest.approx(NOTCH_TIP)
    assert path[-1, 0] == pytest.approx(0.1)
    assert np.abs(path[:, 1] - 0.1).max() < 0.005
    # before the crack grew, there is no path: the notch is a seed only
    assert res.at_step(cut_step(res) - 1).crack_paths() == []


def test_crack_records(run):
    res, _, _ = run
    (rec,) = res.cracks
    assert (rec.index, rec.origin, rec.born, rec.branches) == (0, "initial", 0, 1)
    assert rec.seed == pytest.approx(np.array([[0.0, 0.1], NOTCH_TIP]))
    (tip,) = rec.tips
    assert tip.state == "boundary" and tip.position == pytest.approx(res.crack_paths()[0][-1])
    assert tip.vertices == len(res.run.cracks.history.increments)
    assert rec.length == pytest.approx(0.1, rel=0.01)
    # at a step before the growth, the tip still sits at the notch tip and grows
    (before,) = res.at_step(cut_step(res) - 1).cracks
    (tip,) = before.tips
    assert tip.state == "growing" and tip.vertices == 0
    assert tip.position == pytest.approx(NOTCH_TIP)


def test_a_run_without_cracks_has_none(scene_builder, tmp_path):
    plain = d.solve(scene_builder(rows=1, cols=1, mesh=0.02, method="monolithic",
                                  check=False))
    assert plain.run.cracks is None
    assert plain.cracks == [] and plain.crack_paths() == []
    assert "cracks" not in plain.summary()
    plain.write_vtu(tmp_path / "plain.vtu")
    assert "crack_face" not in meshio.read(tmp_path / "plain.vtu").point_data


def test_step_table_has_the_cracks_of_every_step(run):
    res, out, _ = run
    rows = res.step_table()
    history = res.run.cracks.history
    assert len(rows) == len(res.steps) == len(history.steps)
    assert sum(r["increments"] for r in rows) == len(history.increments)
    k = cut_step(res)
    assert rows[k]["elements_updated"] == len({e for i in history.increments for e in i.elements})
    assert all(r["elements_updated"] == 0 for i, r in enumerate(rows) if i != k)
    # one growing tip up to the cut; none after, and nothing left to check
    assert [r["tips"] for r in rows] == [1] * k + [0] * (len(rows) - k)
    assert all(r["smallest_d"] > 0 for r in rows[:k])
    assert all(r["smallest_d"] is None for r in rows[k:])
    with open(out / "steps.csv") as f:
        table = list(csv.DictReader(f))
    assert [int(r["increments"]) for r in table] == [r["increments"] for r in rows]
    assert table[-1]["smallest_d"] == "" and float(table[0]["smallest_d"]) > 0


def test_cracks_csv_lists_the_seed_and_every_path_vertex(run):
    res, out, _ = run
    with open(out / "cracks.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["crack", "branch", "vertex", "x", "y", "step"]
    (path,) = res.crack_paths()
    assert len(rows) == 2 + len(path)
    seed = [r for r in rows if r["branch"] == "-1"]
    grown = [r for r in rows if r["branch"] == "0"]
    xy = np.array([[float(r["x"]), float(r["y"])] for r in grown])
    assert np.abs(xy - path).max() < 1e-9
    assert [int(r["vertex"]) for r in grown] == list(range(len(path)))
    assert {int(r["step"]) for r in seed} == {0}
    # the path's first vertex is the seed's; every other one was added in an increment
    steps = [int(r["step"]) for r in grown]
    assert steps[0] == 0
    assert steps[1:] == [i.step for i in res.run.cracks.history.increments]


def test_summary_cracks_section(run):
    res, out, _ = run
    s = json.loads((out / "summary.json").read_text())
    c = s["cracks"]
    cr = res.run.cracks
    assert (c["count"], c["increments"], c["rule"], c["control"]) == (
        1, len(cr.history.increments), "pole", "displacement")
    assert c["tip_radius"] == cr.radius and c["increment_length"] == cr.increment
    top = [abs(r["reactions"]["top"][1]) for r in res.step_table()]
    (onset,) = c["onsets"]
    # the crack starts between two steps: the peak is its onset, above every step's load
    assert c["peak"] == onset and abs(onset["reaction"]) > max(top)
    assert c["peak"]["displacement"] == pytest.approx(2e-5 * onset["factor"])
    assert onset["step"] == cut_step(res) + 1 and onset["factor"] == cr.onsets[0].factor
    # the load at the onset is above the last step before it (the model is linear there)
    assert onset["reaction"] > top[cut_step(res) - 1]
    assert c["cracks"][0]["tips"][0]["state"] == "boundary"


def test_load_displacement_softens_after_the_cut(run):
    res, _, _ = run
    curve = res.load_curve()
    load = curve.load
    k = cut_step(res)
    assert curve.peak == k - 1 and load[k - 1] > 0
    assert np.all(np.diff(load[:k]) > 0)  # linear up to the peak
    assert np.all(load[k:] < 0.1 * load[curve.peak])
    assert curve.displacement == pytest.approx([2e-5 * st.factor for st in res.steps])


def test_the_load_curve_with_its_onsets_peaks_at_the_onset(run):
    """The curve with the onsets has each onset before its step's point: its load is the
    summary's peak, above every step's, at the onset's displacement."""
    res, _, _ = run
    plain, full = res.load_curve(), res.load_curve(onsets=True)
    (onset,) = res.summary()["cracks"]["onsets"]
    assert full.onset.sum() == 1 and len(full.load) == len(plain.load) + 1
    k = int(np.flatnonzero(full.onset)[0])
    assert full.peak == k and full.step[k] == full.step[k + 1] == onset["step"]
    assert full.load[k] == pytest.approx(abs(onset["reaction"]), rel=1e-12)
    assert full.load[k] > plain.load.max()
    assert full.displacement[k - 1] < full.displacement[k] < full.displacement[k + 1]
    np.testing.assert_array_equal(np.delete(full.load, k), plain.load)


def test_write_gives_the_crack_figures_and_one_vtu_per_step_on_its_mesh(run):
    res, out, written = run
    names = {p.name for p in written}
    assert {"cracks.csv", "cracks.png", "load_displacement.png", "steps.csv", "steps.pvd",
            "result.vtu", "summary.json", "deformed.png"} <= names
    for name in ("cracks.png", "load_displacement.png"):
        assert (out / name).read_bytes()[:8] == PNG_SIGNATURE
    for k, st in enumerate(res.steps):
        m = meshio.read(out / f"step_{st.step:04d}.vtu")
        at = res.at_step(k)
        # each step on its own mesh: the cut remeshed, so the node counts differ
        assert len(m.points) == len(at.points)
        assert len(m.cells_dict["triangle"]) == len(at.triangles)
        face = m.point_data["crack_face"]
        assert np.array_equal(face, at.crack_face.astype(face.dtype))
        assert face.sum() > 0  # the notch faces, from the first step on
    assert len({len(meshio.read(out / f"step_{st.step:04d}.vtu").points)
                for st in res.steps}) > 1
    # at the last step, the crack-face copies are the nodes of the crack-face pairs
    faces = res.run.cracks.faces
    assert set(np.flatnonzero(res.crack_face)) == set(faces.a) | set(faces.b)
    pvd = (out / "steps.pvd").read_text()
    assert pvd.count("<DataSet") == len(res.steps)


def test_a_cracking_run_without_interfaces_has_no_twin_pairs_to_report(run):
    """No twin pair is relaxed in the strip: the pair table and the contact quality are
    empty, as for a bonded run (they used to raise AttributeError on a cracking run)."""
    res, _, _ = run
    assert res.contact is None
    assert res.pair_table() == {} and res.contact_quality() == {}
