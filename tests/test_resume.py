"""Long runs resume (decm_fast.analysis.checkpoint): a run killed with SIGKILL in the middle
of a load step, resumed with ``decm run --resume``, gives the uninterrupted run's result;
a checkpoint of another scene is refused."""

import json
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import meshio
import numpy as np
import pytest

SCENES = Path(__file__).parent.parent / "scenes"

KILLED = textwrap.dedent("""
    import os, signal, sys
    from decm_fast.contact import SETTLES
    from decm_fast.cli import main

    real = SETTLES["align"]
    def settle(prob, ps, k, *args, **kw):
        if k == int(sys.argv[1]):  # the checkpoint of step k - 1 is on disk: die mid-step
            os.kill(os.getpid(), signal.SIGKILL)
        return real(prob, ps, k, *args, **kw)
    SETTLES["align"] = settle
    sys.exit(main(sys.argv[2:]))
""")


def run(args, code=None, check=True):
    cmd = [sys.executable, "-c", code, *args] if code else \
        [sys.executable, "-m", "decm_fast.cli", *args]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if check:
        assert p.returncode == 0, p.stderr[-2000:]
    return p


def fields(out: Path) -> dict:
    mesh = meshio.read(out / "result.vtu")
    return {"u": mesh.point_data["displacement"], "stress": mesh.cell_data["stress"][0],
            "summary": json.loads((out / "summary.json").read_text())}


def whole_and_killed(tmp_path, scene: Path, step: int, code: str) -> tuple:
    """The folders of an uninterrupted run of ``scene`` and of one that ``code`` killed with
    SIGKILL in load step ``step``, leaving its checkpoint and nothing else."""
    whole, broken = tmp_path / "whole", tmp_path / "broken"
    run(["run", str(scene), "--out", str(whole), "--no-figures", "-q"])
    p = run([str(step), "run", str(scene), "--out", str(broken), "--no-figures", "-q"],
            code=code, check=False)
    assert p.returncode == -9  # SIGKILL
    assert (broken / ".checkpoint" / "state.pkl").is_file()
    assert not (broken / "summary.json").exists()  # nothing else was written
    return whole, broken


def test_a_killed_contact_run_resumes_to_the_same_result(tmp_path):
    scene = SCENES / "contact_friction_blocks.toml"  # 15 load steps of contact
    whole, broken = whole_and_killed(tmp_path, scene, 6, KILLED)
    run(["run", str(scene), "--out", str(broken), "--no-figures", "-q", "--resume"])
    a, b = fields(whole), fields(broken)
    assert np.abs(a["u"] - b["u"]).max() <= 1e-14 * np.abs(a["u"]).max()
    assert np.abs(a["stress"] - b["stress"]).max() <= 1e-14 * np.abs(a["stress"]).max()
    sa, sb = a["summary"], b["summary"]
    assert sa["iterations"] == sb["iterations"] and sa["umax"] == pytest.approx(sb["umax"],
                                                                                 rel=1e-14)
    assert [s["counts"] for s in sa["steps"]] == [s["counts"] for s in sb["steps"]]
    assert not (broken / ".checkpoint").exists()  # a finished run leaves no checkpoint


def test_a_checkpoint_of_another_scene_is_refused(tmp_path):
    scene = SCENES / "contact_friction_blocks.toml"
    out = tmp_path / "out"
    p = run(["4", "run", str(scene), "--out", str(out), "--no-figures", "-q"],
            code=KILLED, check=False)
    assert p.returncode == -9
    other = tmp_path / "other.toml"
    shutil.copy(scene, other)
    other.write_text(other.read_text().replace("count = 15", "count = 14"))
    p = run(["run", str(other), "--out", str(out), "-q", "--resume"], check=False)
    assert p.returncode == 2 and "another scene or version" in p.stderr
    assert "Traceback" not in p.stderr
    p = run(["run", str(scene), "--out", str(tmp_path / "none"), "-q", "--resume"],
            check=False)
    assert p.returncode == 2 and "holds no checkpoint" in p.stderr


def test_resume_by_the_folder_alone(tmp_path):
    """``decm run --resume DIR``: the scene is the one the checkpoint saved."""
    scene = SCENES / "contact_friction_blocks.toml"
    whole, broken = whole_and_killed(tmp_path, scene, 9, KILLED)
    run(["run", "--resume", str(broken), "--no-figures", "-q"])
    a, b = fields(whole), fields(broken)
    assert np.abs(a["u"] - b["u"]).max() <= 1e-14 * np.abs(a["u"]).max()
    assert a["summary"]["scene"] == b["summary"]["scene"]
    p = run(["run", "-q"], check=False)  # neither a scene nor a folder to resume
    assert p.returncode == 2 and "needs SCENE and --out" in p.stderr


KILLED_CRACKING = textwrap.dedent("""
    import os, signal, sys
    from decm_fast.analysis.cracking import CrackingAnalysis
    from decm_fast.cli import main

    real = CrackingAnalysis.change
    def change(self, k, *args, **kw):
        if k == int(sys.argv[1]):  # the first increment of step k: die mid-step, mid-remesh
            os.kill(os.getpid(), signal.SIGKILL)
        return real(self, k, *args, **kw)
    CrackingAnalysis.change = change
    sys.exit(main(sys.argv[2:]))
""")


def test_a_killed_cracking_run_resumes_to_the_same_result(tmp_path):
    # the wing crack grows in steps 4, 5 and 6 (12 increments): killed in the middle of
    # step 5, it resumes from the cracks, field and pair states that step 4 left
    scene = SCENES / "crack_wing_compression.toml"
    whole, broken = whole_and_killed(tmp_path, scene, 5, KILLED_CRACKING)
    run(["run", str(scene), "--out", str(broken), "--no-figures", "-q", "--resume"])
    a, b = fields(whole), fields(broken)
    assert a["u"].shape == b["u"].shape  # the same mesh at the end
    assert np.abs(a["u"] - b["u"]).max() <= 1e-14 * np.abs(a["u"]).max()
    assert np.abs(a["stress"] - b["stress"]).max() <= 1e-14 * np.abs(a["stress"]).max()
    sa, sb = a["summary"], b["summary"]
    assert sa["cracks"] == sb["cracks"]
    assert not (broken / ".checkpoint").exists()


KILLED_CONTROLLED = textwrap.dedent("""
    import os, signal, sys
    from decm_fast.contact.opening import CrackControl
    from decm_fast.cli import main

    real = CrackControl.advance
    def advance(self, prob, ps, step, *args, **kw):
        if step == int(sys.argv[1]):  # the step's first solve: die mid-step
            os.kill(os.getpid(), signal.SIGKILL)
        return real(self, prob, ps, step, *args, **kw)
    CrackControl.advance = advance
    sys.exit(main(sys.argv[2:]))
""")


def test_a_killed_run_under_the_opening_control_resumes_to_the_same_result(tmp_path):
    # the snap-back bar, killed in step 30 (past its peak, the load factor falling): it
    # resumes with the control's advance and direction as step 29 left them
    scene = SCENES / "crack_cohesive_snap_back.toml"
    whole, broken = whole_and_killed(tmp_path, scene, 30, KILLED_CONTROLLED)
    run(["run", str(scene), "--out", str(broken), "--no-figures", "-q", "--resume"])
    a, b = fields(whole), fields(broken)
    assert np.abs(a["u"] - b["u"]).max() <= 1e-14 * np.abs(a["u"]).max()
    assert a["summary"]["steps"] == b["summary"]["steps"]
    assert not (broken / ".checkpoint").exists()


def test_a_scene_with_cracks_refuses_a_checkpoint_without_them(tmp_path):
    # a checkpoint of the crack scene whose state is not a cracking run's (as a run without
    # cracks saves it): refused when the checkpoint is loaded, naming --resume, before any
    # work; the state a cracking run saves is taken
    import decm_fast as d
    from decm_fast.analysis.checkpoint import Checkpoint
    from decm_fast.analysis.crack_state import CrackState
    from decm_fast.fracture.setup import FractureSetup

    scene = d.load_scene(SCENES / "crack_wing_compression.toml")
    checkpoint = Checkpoint(tmp_path, scene)
    checkpoint.save([], None)
    with pytest.raises(d.SceneError, match="a run without cracks") as info:
        checkpoint.load()
    assert info.value.key == "--resume"
    with pytest.raises(d.SceneError, match="a run without cracks"):
        d.solve(scene, checkpoint=checkpoint, resume=True)
    state = CrackState.start(FractureSetup.of(scene).initial_cracks(scene), "monolithic",
                             1e-8)
    checkpoint.save([], state)
    saved = checkpoint.load()
    assert isinstance(saved.carry, CrackState) and saved.carry.model is None


KILLED_SECANT = textwrap.dedent("""
    import os, signal, sys
    from decm_fast.solvers.secant import SecantIteration
    from decm_fast.cli import main

    real = SecantIteration.solve
    calls = []
    def solve(self, *args, **kw):
        calls.append(1)
        if len(calls) == int(sys.argv[1]):  # load step k's secant iterations: die in them
            os.kill(os.getpid(), signal.SIGKILL)
        return real(self, *args, **kw)
    SecantIteration.solve = solve
    sys.exit(main(sys.argv[2:]))
""")


def test_a_killed_secant_run_resumes_to_the_same_result(tmp_path):
    # the effective-law scene: 3 steps, killed in the secant iterations of step 3; the
    # resumed run starts step 3 from step 2's field and secant state, as the whole one did
    scene = SCENES / "law_3x3_compression.toml"
    whole, broken = whole_and_killed(tmp_path, scene, 3, KILLED_SECANT)
    run(["run", str(scene), "--out", str(broken), "--no-figures", "-q", "--resume"])
    a, b = fields(whole), fields(broken)
    assert np.abs(a["u"] - b["u"]).max() <= 1e-12 * np.abs(a["u"]).max()
    assert np.abs(a["stress"] - b["stress"]).max() <= 1e-12 * np.abs(a["stress"]).max()
    assert [s["iterations"] for s in a["summary"]["steps"]] == \
        [s["iterations"] for s in b["summary"]["steps"]]
