"""End-to-end tests of the ``decm`` command on small valid scenes.

Most runs call :func:`decm_fast.cli.main` in-process; one goes through the installed console
script. The scene is the paper's 1 x 3 row (``scenes/paper_1x3.toml``) on a coarse mesh.
"""

import json
import os
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest

from decm_fast.cli import main

ROOT = Path(__file__).resolve().parent.parent
PAPER_1X3 = ROOT / "scenes" / "paper_1x3.toml"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FIGURES = ("sxx.png", "syy.png", "sxy.png", "deformed.png")
TIMINGS = ("mesh", "assemble", "factor", "solve", "total")


def _edit(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, f"{old!r} must occur once in the scene"
    return text.replace(old, new)


def coarse_scene(directory: Path) -> Path:
    """paper_1x3.toml with a 10 mm mesh (the shipped one uses 4 mm)."""
    text = _edit(PAPER_1X3.read_text(), "[mesh]\nsize = 0.004\n", "[mesh]\nsize = 0.01\n")
    path = directory / "paper_1x3.toml"
    path.write_text(text)
    return path


def diverging_scene(directory: Path) -> Path:
    """1 x 3 row with a round inclusion 1000 x stiffer touching all four element sides."""
    text = coarse_scene(directory).read_text()
    text = _edit(text, "matrix = { E = 2.0e7, nu = 0.3 }",
                 "matrix = { E = 2.0e7, nu = 0.3 }\nstiff = { E = 2.0e10, nu = 0.3 }")
    text = _edit(text, "[[supports]]", '[[inclusions]]\nshape = "circle"\n'
                 'center = [0.025, 0.025]\nradius = 0.025\nmaterial = "stiff"\n\n[[supports]]')
    path = directory / "touching_inclusions.toml"
    path.write_text(text)
    return path


def snapshot(directory: Path) -> dict:
    return {str(p.relative_to(directory)): p.read_bytes()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def png_size(path: Path) -> tuple[int, int]:
    """Width and height from the IHDR chunk, after checking the PNG signature."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path.name} is not a PNG file"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def read_summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def decm_run(tmp_path_factory):
    """One full ``decm run`` (decm method, figures on) shared by the checks below."""
    base = tmp_path_factory.mktemp("decm_run")
    scene = coarse_scene(base)
    out = base / "out"
    rc = main(["run", str(scene), "--out", str(out)])
    return rc, out


def test_run_exit_code_and_files(decm_run):
    rc, out = decm_run
    assert rc == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["result.vtu", "summary.json", "convergence.png", *FIGURES])


def test_run_summary(decm_run):
    _, out = decm_run
    s = read_summary(out)
    assert s["scene"] == "paper_1x3"
    assert s["method"] == "decm"
    # converged is the history's measured final gap against tol, not a constant
    assert s["converged"] is True and s["history"]["converged"] is True
    assert s["history"]["final_gap"] == s["max_gap"] < s["tol"]
    assert isinstance(s["iterations"], int) and s["iterations"] >= 1
    assert s["tol"] == pytest.approx(1e-8)
    assert 0.0 <= s["max_gap"] < s["tol"]
    assert s["dofs"] == 2 * s["nodes"] > 0
    assert s["elements"] == 3
    assert set(TIMINGS) <= set(s["timings"])
    assert all(s["timings"][k] >= 0.0 for k in TIMINGS)
    assert s["timings"]["total"] >= s["timings"]["solve"]
    assert s["reference"]["method"] == "monolithic"
    assert 0.0 <= s["reference"]["relative_error"] < 10 * s["tol"]
    # the clamped base carries the 500 N horizontal load
    fx, fy = s["reaction_resultants"]["bottom"]
    assert fx == pytest.approx(-500.0, rel=1e-6)
    assert abs(fy) < 1e-4
    # a 500 N shear on a 20 MPa block of 50 mm: a fraction of a millimetre
    assert 1e-5 < s["umax"] < 1e-3
    assert len(s["history"]["gaps"]) == s["iterations"]


def test_run_vtu(decm_run):
    _, out = decm_run
    s = read_summary(out)
    mesh = meshio.read(out / "result.vtu")
    n_nodes, n_tri = s["nodes"], s["triangles"]
    assert mesh.points.shape == (n_nodes, 3)
    assert len(mesh.cells) == 1 and mesh.cells[0].type == "triangle"
    assert mesh.cells[0].data.shape == (n_tri, 3)
    assert mesh.cells[0].data.min() == 0 and mesh.cells[0].data.max() == n_nodes - 1

    u = mesh.point_data["displacement"]
    assert u.shape == (n_nodes, 3)
    assert np.all(u[:, 2] == 0.0)
    assert np.sqrt((u**2).sum(1)).max() == pytest.approx(s["umax"], rel=1e-9)

    stress = mesh.cell_data["stress"][0]
    principal = mesh.cell_data["principal"][0]
    material = mesh.cell_data["material"][0]
    element = mesh.cell_data["element"][0]
    assert stress.shape == (n_tri, 3) and np.isfinite(stress).all()
    assert np.abs(stress).max() > 0.0
    assert principal.shape == (n_tri, 3)
    assert np.all(principal[:, 0] >= principal[:, 1] - 1e-9 * np.abs(principal[:, :2]).max())
    assert material.shape == (n_tri,) and set(np.unique(material)) == {0}
    assert element.shape == (n_tri,) and set(np.unique(element)) == {0, 1, 2}


def test_run_figures(decm_run):
    _, out = decm_run
    for name in (*FIGURES, "convergence.png"):
        path = out / name
        width, height = png_size(path)
        assert width >= 200 and height >= 150, name
        assert path.stat().st_size > 5_000, name


def test_run_prints_table(tmp_path, capsys):
    scene = coarse_scene(tmp_path)
    rc = main(["run", str(scene), "--out", str(tmp_path / "out"), "--no-figures"])
    captured = capsys.readouterr()
    assert rc == 0
    assert "decm run: done in" in captured.out
    assert "paper_1x3" in captured.out
    assert "vs monolithic" in captured.out
    assert str(tmp_path / "out") in captured.out


def test_monolithic(tmp_path, decm_run):
    scene = coarse_scene(tmp_path)
    out = tmp_path / "out"
    assert main(["run", str(scene), "--out", str(out), "--method", "monolithic", "-q"]) == 0
    names = {p.name for p in out.iterdir()}
    assert names == {"result.vtu", "summary.json", *FIGURES}
    assert "convergence.png" not in names
    s = read_summary(out)
    assert s["method"] == "monolithic"
    assert s["iterations"] == 0
    # a direct solve's one gap: the normwise backward error of the factorized system
    assert s["history"]["measure"] == "normwise backward error"
    assert 0.0 < s["max_gap"] < 1e-14 and s["converged"] is True
    assert "reference" not in s
    # same mesh, same answer as the decm run
    assert s["umax"] == pytest.approx(read_summary(decm_run[1])["umax"], rel=1e-6)


def test_no_figures_and_overrides(tmp_path):
    scene = coarse_scene(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("kept")
    rc = main(["run", str(scene), "--out", str(out), "--no-figures", "--tol", "1e-6",
               "--max-cycles", "500", "--no-check", "-q"])
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt", "result.vtu", "summary.json"]
    assert (out / "keep.txt").read_text() == "kept"
    s = read_summary(out)
    assert s["tol"] == pytest.approx(1e-6)
    assert s["max_gap"] < 1e-6
    assert s["reference"]["relative_error"] is None
    solver = s["scene_definition"]["solver"]
    assert solver["max_cycles"] == 500 and solver["check"] is False


def test_quiet_prints_nothing(tmp_path, capsys):
    scene = coarse_scene(tmp_path)
    rc = main(["run", str(scene), "--out", str(tmp_path / "out"), "--no-figures", "--quiet"])
    captured = capsys.readouterr()
    assert rc == 0
    assert captured.out == ""
    assert (tmp_path / "out" / "summary.json").is_file()


def test_check_valid_scene(tmp_path, capsys):
    scene = coarse_scene(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["check", str(scene)]) == 0
    captured = capsys.readouterr()
    assert f"{scene}: valid (1 x 3 elements, 1 materials, 1 loads)" in captured.out
    assert captured.err == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_convergence_error_writes_nothing(tmp_path, capsys):
    scene = diverging_scene(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "sentinel.txt").write_text("untouched")
    before, parent = snapshot(out), sorted(p.name for p in tmp_path.iterdir())
    rc = main(["run", str(scene), "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 3
    assert "ConvergenceError" in captured.err
    assert "diverge" in captured.err
    assert "nothing was written" in captured.err
    assert captured.out == ""
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == parent


def test_demo(tmp_path):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--no-figures", "-q"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["result.vtu", "summary.json"]
    s = read_summary(out)
    assert s["scene"] == "paper_3x3_inclusions"
    assert s["method"] == "decm"
    assert s["elements"] == 9
    assert s["converged"] is True and s["iterations"] > 1
    assert s["reference"]["relative_error"] < 10 * s["tol"]
    # round stiff inclusions: two materials in the mesh
    material = meshio.read(out / "result.vtu").cell_data["material"][0]
    assert set(np.unique(material)) == {0, 1}


def _console_script() -> str:
    script = Path(sys.executable).with_name("decm")
    if script.is_file():
        return str(script)
    found = shutil.which("decm")
    assert found is not None, "the decm console script is not installed"
    return found


def test_console_script(tmp_path):
    decm = _console_script()
    scene = coarse_scene(tmp_path)
    out = tmp_path / "out"
    ok = subprocess.run([decm, "run", str(scene), "--out", str(out), "--no-figures"],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert "decm run: done in" in ok.stdout
    assert read_summary(out)["converged"] is True

    bad = tmp_path / "bad.toml"
    bad.write_text(_edit(scene.read_text(), "rows = 1", "rows = 0"))
    refused = subprocess.run([decm, "run", str(bad), "--out", str(tmp_path / "bad_out")],
                             capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2
    assert "grid.rows = 0: must be a positive integer" in refused.stderr
    assert not (tmp_path / "bad_out").exists()


def test_a_checkout_that_was_never_installed_says_how_to_install(tmp_path):
    # the package, its kernels and scenes as a clone has them, with the dependencies
    # importable but no install of decm_fast (no editable finder: site is not processed):
    # the import names the missing kernels and the command that installs them, and no
    # top-level folder of the repository becomes a subpackage
    root = Path(__file__).resolve().parent.parent
    for name in ("decm_fast", "kernels", "scenes", "bench"):
        shutil.copytree(root / name, tmp_path / name,
                        ignore=shutil.ignore_patterns("__pycache__", "results"))
    site = [p for p in sys.path if p.endswith("site-packages")]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), *site])
    p = subprocess.run([sys.executable, "-S", "-c", "import decm_fast"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 1
    assert "ImportError: decm_fast.kernels is missing" in p.stderr
    assert "bash scripts/setup.sh" in p.stderr
    p = subprocess.run([sys.executable, "-S", "-c", "import decm_fast.bench"], cwd=tmp_path,
                       env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 1 and "decm_fast.kernels is missing" in p.stderr


def test_the_installed_package_holds_no_repository_folder():
    # the installed package maps kernels/ and scenes/ into it, nothing else of the checkout
    import importlib.util

    assert importlib.util.find_spec("decm_fast.kernels") is not None
    assert importlib.util.find_spec("decm_fast.scenes") is not None
    for name in ("bench", "tests", "scripts", "docs"):
        assert importlib.util.find_spec(f"decm_fast.{name}") is None, name


def test_a_cracking_run_that_fails_reports_its_increments(tmp_path, capsys):
    # the plate with a hole, allowed one increment per step: max_increments is reached, the
    # CLI says so with the last increments, and writes nothing
    text = _edit((ROOT / "scenes" / "crack_plate_hole.toml").read_text(),
                 "max_increments = 100", "max_increments = 1")
    scene = tmp_path / "hole.toml"
    scene.write_text(text)
    out = tmp_path / "out"
    rc = main(["run", str(scene), "--out", str(out), "-q"])
    captured = capsys.readouterr()
    assert rc == 3
    assert "ConvergenceError" in captured.err and "max_increments = 1" in captured.err
    assert "last increments:" in captured.err and "nothing was written" in captured.err
    assert "Traceback" not in captured.err
    assert not out.exists()


def test_no_hidden_monolithic_solve(tmp_path, monkeypatch):
    """The library never solves monolithically unless asked; ``decm run`` compares below
    CHECK_DOFS DOFs (and with ``--check``), and every summary carries the equilibrium
    residual of its fields."""
    import decm_fast as d
    from decm_fast import cli

    scene = coarse_scene(tmp_path)
    res = d.solve(d.load_scene(scene), method="decm-fast")
    assert res.reference_error is None and "check" not in res.timings
    assert res.summary()["equilibrium"]["residual"] <= res.summary()["equilibrium"]["bound"]
    out = tmp_path / "small"
    assert main(["run", str(scene), "--out", str(out), "--no-figures", "-q"]) == 0
    s = read_summary(out)
    assert s["dofs"] <= cli.CHECK_DOFS and s["reference"]["relative_error"] < 10 * s["tol"]
    assert 0 <= s["equilibrium"]["residual"] <= s["equilibrium"]["bound"]
    monkeypatch.setattr(cli, "CHECK_DOFS", 10)  # as if the scene were large
    out = tmp_path / "large"
    assert main(["run", str(scene), "--out", str(out), "--no-figures", "-q"]) == 0
    assert read_summary(out)["reference"]["relative_error"] is None
    out = tmp_path / "asked"
    assert main(["run", str(scene), "--out", str(out), "--no-figures", "--check", "-q"]) == 0
    assert read_summary(out)["reference"]["relative_error"] < 1e-6


def test_an_output_that_cannot_be_written_is_refused_before_the_solve(tmp_path, capsys):
    """``--out`` naming a file, a path under a file, or a device: exit 2 at once, with the
    reason, and nothing written (before, the whole solve ran and then FileExistsError)."""
    scene = coarse_scene(tmp_path)
    a_file = tmp_path / "a_file"
    a_file.write_text("kept")
    for out, why in ((a_file, "is not a folder"), (a_file / "sub", "which is a file"),
                     (Path("/dev/null"), "is not a folder")):
        assert main(["run", str(scene), "--out", str(out), "-q"]) == 2
        err = capsys.readouterr().err
        assert why in err and "Traceback" not in err
    assert a_file.read_text() == "kept"


def test_summary_is_strict_json(tmp_path):
    """A 1 x 1 grid (no twin nodes: no CG iteration, no condition estimate) and a scene
    without loads: every number in summary.json is finite or null."""
    from conftest import grid_scene

    import decm_fast as d

    def refuse(token):
        raise ValueError(f"not strict JSON: {token}")

    for scene in (grid_scene(1, 1, mesh=0.01),
                  replace_loads(grid_scene(2, 2, mesh=0.01), ())):
        res = d.solve(scene, method="decm-fast")
        out = tmp_path / scene.name
        res.write(out, figures=False, vtu=False)
        s = json.loads((out / "summary.json").read_text(), parse_constant=refuse)
        assert s["equilibrium"]["residual"] is not None


def replace_loads(scene, loads):
    from dataclasses import replace

    return replace(scene, loads=loads, name=scene.name + "_unloaded")
