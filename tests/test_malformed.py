"""Malformed scene files: each is refused with a clear SceneError, and ``decm run`` writes nothing.

Every file in ``tests/malformed/`` is one edit away from a valid small scene. Its first line is
``# expect: <substring>``: a piece of the error message naming the offending key and its value
as the message prints them. ``{path}`` in the substring stands for the file's path (the value
of the ``<file>`` key of a TOML syntax error).
"""

import shutil
from pathlib import Path

import pytest

import decm_fast
from decm_fast.cli import main

HERE = Path(__file__).parent
CORPUS = sorted((HERE / "malformed").glob("*.toml"))
VALID = HERE.parent / "scenes" / "paper_1x3.toml"
PREFIX = "# expect: "
SENTINEL = "sentinel: must survive a failed run\n"


def expected(path: Path) -> str:
    # the first line is ASCII even in the file that is deliberately not UTF-8
    first = path.read_bytes().splitlines()[0].decode("ascii")
    assert first.startswith(PREFIX), f"{path.name}: first line must be '{PREFIX}<substring>'"
    text = first[len(PREFIX):].strip()
    assert " = " in text, f"{path.name}: the expected text must name a key and its value"
    return text.replace("{path}", str(path))


def snapshot(directory: Path) -> dict:
    """Every file under ``directory`` (relative path -> bytes)."""
    return {str(p.relative_to(directory)): p.read_bytes()
            for p in sorted(directory.rglob("*")) if p.is_file()}


@pytest.fixture
def out(tmp_path):
    """A pre-existing output folder holding one sentinel file."""
    d = tmp_path / "out"
    d.mkdir()
    (d / "sentinel.txt").write_text(SENTINEL)
    return d


def test_corpus_is_large_enough():
    assert len(CORPUS) >= 15, [p.name for p in CORPUS]
    # distinct expectations: no two files test the same message
    texts = [expected(p) for p in CORPUS]
    assert len(set(texts)) == len(texts)


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_load_scene_names_key_and_value(path):
    with pytest.raises(decm_fast.SceneError) as info:
        decm_fast.load_scene(str(path))
    message = str(info.value)
    assert expected(path) in message
    # the structured parts agree with the message
    assert message.startswith(f"{info.value.key} = ")


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_cli_run_refuses_and_writes_nothing(path, out, capsys):
    before_out, before_parent = snapshot(out), sorted(p.name for p in out.parent.iterdir())
    rc = main(["run", str(path), "--out", str(out), "--no-check"])
    captured = capsys.readouterr()
    assert rc == 2
    assert "decm: error in scene: " in captured.err
    assert expected(path) in captured.err
    assert captured.out == ""
    assert snapshot(out) == before_out
    assert (out / "sentinel.txt").read_text() == SENTINEL
    # no temporary folder left next to the output folder either
    assert sorted(p.name for p in out.parent.iterdir()) == before_parent


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_cli_check_refuses(path, capsys):
    rc = main(["check", str(path)])
    captured = capsys.readouterr()
    assert rc == 2
    assert expected(path) in captured.err
    assert captured.out == ""


def test_missing_out_folder_is_not_created(tmp_path, capsys):
    bad = HERE / "malformed" / "grid_rows_zero.toml"
    target = tmp_path / "does" / "not" / "exist"
    rc = main(["run", str(bad), "--out", str(target)])
    assert rc == 2
    assert "grid.rows = 0" in capsys.readouterr().err
    assert not target.exists()
    assert not (tmp_path / "does").exists()
    assert list(tmp_path.iterdir()) == []


def test_missing_scene_file(tmp_path, out, capsys):
    before = snapshot(out)
    missing = tmp_path / "no_such_scene.toml"
    rc = main(["run", str(missing), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert f"<file> = {str(missing)!r}: cannot be read" in err
    assert snapshot(out) == before


@pytest.fixture
def valid_scene(tmp_path):
    path = tmp_path / "paper_1x3.toml"
    shutil.copy(VALID, path)
    decm_fast.load_scene(path)  # really valid, so the failures below come from the overrides
    return path


@pytest.mark.parametrize("args, message", [
    (["--tol", "0"], "solver.tol = 0.0: must be positive"),
    (["--tol", "1.5"], "solver.tol = 1.5: must be less than 1"),
    (["--tol", "nan"], "solver.tol = nan: must be finite"),
    (["--max-cycles", "0"], "solver.max_cycles = 0: must be a positive integer"),
], ids=["tol0", "tol1.5", "tolnan", "max_cycles0"])
def test_bad_override_refused(valid_scene, out, capsys, args, message):
    before = snapshot(out)
    rc = main(["run", str(valid_scene), "--out", str(out), *args])
    err = capsys.readouterr().err
    assert rc == 2
    assert message in err
    assert snapshot(out) == before


def test_bad_method_rejected_by_argparse(valid_scene, out, capsys):
    before = snapshot(out)
    with pytest.raises(SystemExit) as info:
        main(["run", str(valid_scene), "--out", str(out), "--method", "foo"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "--method" in err and "'foo'" in err
    assert snapshot(out) == before
