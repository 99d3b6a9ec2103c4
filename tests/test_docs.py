"""The documentation (docs/) cannot drift from the code.

- The scene-key reference (docs/reference/scene.md) documents exactly the keys the scene
  dataclasses have, with their defaults: the keys are walked from the classes that
  ``decm_fast.scene`` exports, through the dataclass fields (never through module paths:
  the scene modules may be split or renamed).
- The CLI reference (docs/reference/cli.md) documents exactly the subcommands and options of
  ``decm``, read from its parser (``decm_fast.cli.parser``).
- The API pages name every public name of ``decm_fast`` and of its subpackages.
- The whole tree builds with ``sphinx-build -W --keep-going``, offline.
- The README keeps its two commands first and unchanged.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import re
import subprocess
import sys
import types
import typing
from pathlib import Path

import pytest

import decm_fast
import decm_fast.scene as scene_api
from decm_fast import cli

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
SCENE_PAGE = DOCS / "reference" / "scene.md"
CLI_PAGE = DOCS / "reference" / "cli.md"
API = DOCS / "reference" / "api"
SUBPACKAGES = ("scene", "mesh", "model", "solvers", "contact", "fracture", "analysis", "output")

# How TOML keys map to the dataclasses (decm_fast/scene/toml.py): every field of a section's
# class is a key of that section, by the same name, and no other key is accepted. A field
# whose type holds a section class is a sub-table: a scene section (``[grid]``), an array of
# tables (``[[elements.override]]``, ``[[loads]]``), an inline table (``bond = {...}``) or a
# table of named tables (``[materials.NAME]``).
#
# Sections that are not fields of Scene: ``[masonry]`` builds a scene's grid, element
# overrides and interfaces from a wall's bricks (Masonry.scene), so the reader takes it
# beside Scene's own sections.
TOML_ONLY = {"masonry": scene_api.Masonry}
# Exported dataclasses that are no section: what ``identify`` returns, read from a test's CSV.
NOT_SECTIONS = {scene_api.Identification}
# Fields that a section derives rather than reads, by (section path, field): none today. (Grid
# fills ``widths`` and ``heights`` from ``size``, but both are also keys a file may give.)
DERIVED: set[tuple[str, str]] = set()

NONE = type(None)


def _section_class(tp) -> tuple[type, str] | None:
    """The dataclass a field's type holds, through ``X | None``, ``tuple[X, ...]`` and
    ``dict[str, X]``, and the path suffix that holds it (``.NAME`` for a dict's entries)."""
    if dataclasses.is_dataclass(tp):
        return tp, ""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        found = [r for r in (_section_class(a) for a in args if a is not NONE) if r]
        return found[0] if found else None
    if origin is tuple and args:
        return _section_class(args[0])
    if origin is dict and len(args) == 2:
        inner = _section_class(args[1])
        return (inner[0], ".NAME" + inner[1]) if inner else None
    return None


def _hints(cls) -> dict:
    # the annotations are strings (``from __future__ import annotations``); the names they use
    # are all exported by decm_fast.scene, whichever module defines each class
    return typing.get_type_hints(cls, localns=vars(scene_api))


def scene_keys() -> dict[str, dataclasses.Field]:
    """Every TOML key of a scene, as ``section.key`` (``key`` at the top level), with its
    field; and every section class reached, in ``scene_keys.classes``."""
    keys: dict[str, dataclasses.Field] = {}
    classes: set[type] = set()

    def walk(cls, path):
        classes.add(cls)
        hints = _hints(cls)
        for f in dataclasses.fields(cls):
            if (path, f.name) in DERIVED:
                continue
            name = f"{path}.{f.name}" if path else f.name
            sub = _section_class(hints[f.name])
            if sub is None:
                keys[name] = f
            else:
                walk(sub[0], name + sub[1])

    walk(scene_api.Scene, "")
    for name, cls in TOML_ONLY.items():
        walk(cls, name)
    scene_keys.classes = classes
    return keys


def documented_scene_keys() -> dict[str, str]:
    """The keys of the tables on the scene reference, with their default cells.

    A key table has the header ``| key | default | what |``; its section is the TOML path in
    the heading above it (``[grid]``, ``[[elements.override]]``, ``[materials.NAME]``), the top
    level under a heading without one. A dotted key (``bond.f_t``) is a key of an inline table.
    """
    out: dict[str, str] = {}
    section, in_table, fence = "", False, False
    for line in SCENE_PAGE.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            fence = not fence
        if fence:
            continue
        if line.startswith("#"):
            m = re.search(r"`\[\[?([A-Za-z_.]+)\]\]?`", line)
            section, in_table = (m.group(1) if m else ""), False
        elif re.match(r"\|\s*key\s*\|\s*default\s*\|\s*what\s*\|", line):
            in_table = True
        elif in_table and line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if set(cells[0]) <= {"-"}:
                continue
            m = re.fullmatch(r"`([A-Za-z_][A-Za-z_.]*)`", cells[0])
            assert m, f"{SCENE_PAGE.name}: a key cell is one code span: {line!r}"
            key = f"{section}.{m.group(1)}" if section else m.group(1)
            assert key not in out, f"{key} is documented twice"
            out[key] = cells[1]
        else:
            in_table = False
    return out


def test_every_scene_key_is_documented_and_no_other():
    keys, documented = scene_keys(), documented_scene_keys()
    missing = sorted(set(keys) - set(documented))
    unknown = sorted(set(documented) - set(keys))
    assert not missing, f"scene keys missing from docs/reference/scene.md: {missing}"
    assert not unknown, f"docs/reference/scene.md documents keys that do not exist: {unknown}"


def test_every_exported_section_class_is_walked():
    scene_keys()
    exported = {getattr(scene_api, n) for n in scene_api.__all__}
    dataclasses_exported = {c for c in exported if isinstance(c, type)
                            and dataclasses.is_dataclass(c)}
    left = dataclasses_exported - scene_keys.classes - NOT_SECTIONS
    assert not left, f"exported scene dataclasses no section reaches: {left}"


def test_top_level_sections_are_the_readers():
    # the reader names the sections it knows when it refuses another one
    with pytest.raises(decm_fast.SceneError) as err:
        decm_fast.scene_from_dict({"no_such_section": 1})
    known = set(err.value.message.split("expected one of ", 1)[1].split(", "))
    tops = {k.split(".")[0] for k in scene_keys()}
    assert known == tops, (known ^ tops)


def _default_matches(cell: str, f: dataclasses.Field) -> bool:
    has_default = f.default is not dataclasses.MISSING or f.default_factory is not \
        dataclasses.MISSING
    if cell.startswith("required"):
        return not has_default
    if cell.startswith("unset"):
        return has_default and f.default is None
    m = re.fullmatch(r"`(.+)`", cell)
    assert m, f"default cell of {f.name}: 'required', 'unset...' or one TOML value: {cell!r}"
    value = tomllib.loads(f"v = {m.group(1)}")["v"]
    default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    if isinstance(default, tuple):
        default = list(default)
    return type(value) is type(default) and value == default


def test_documented_defaults_are_the_dataclasses():
    keys, documented = scene_keys(), documented_scene_keys()
    wrong = [f"{k}: {documented[k]!r}" for k in sorted(set(keys) & set(documented))
             if not _default_matches(documented[k], keys[k])]
    assert not wrong, "defaults in docs/reference/scene.md that the dataclasses do not have: " \
        + "; ".join(wrong)


def test_the_scene_reference_fails_on_a_missing_key(monkeypatch, tmp_path):
    # the check can fail: drop one row and it names the key
    page = tmp_path / "scene.md"
    page.write_text(SCENE_PAGE.read_text(encoding="utf-8").replace(
        "| `inclusion_size` |", "| `inclusion_sizes` |"), encoding="utf-8")
    monkeypatch.setattr(sys.modules[__name__], "SCENE_PAGE", page)
    keys, documented = scene_keys(), documented_scene_keys()
    assert "mesh.inclusion_size" in set(keys) - set(documented)
    assert "mesh.inclusion_sizes" in set(documented) - set(keys)


# --- the command line --------------------------------------------------------------------

def cli_options() -> dict[str, set[str]]:
    """Every subcommand of ``decm`` with its options and positionals, from its parser."""
    top = cli.parser()
    (subparsers,) = [a for a in top._actions if isinstance(a, argparse._SubParsersAction)]
    out = {}
    for sub, p in subparsers.choices.items():
        names = set()
        for action in p._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            names |= set(action.option_strings) if action.option_strings else {action.dest}
        out[sub] = names
    return out


def documented_cli() -> dict[str, set[str]]:
    """The options in the tables of the CLI reference, under ``## `decm SUB` `` headings."""
    out: dict[str, set[str]] = {}
    sub, fence = None, False
    for line in CLI_PAGE.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            fence = not fence
        if fence:
            continue
        m = re.match(r"^#+ `decm ([a-z]+)`", line)
        if m:
            sub = m.group(1)
            out.setdefault(sub, set())
        elif line.startswith("#"):
            sub = None
        elif sub and line.startswith("| `"):
            first = line.strip("|").split("|")[0]
            out[sub] |= set(re.findall(r"`([^`\s]+)`", first))
    return out


def test_every_cli_option_is_documented_and_no_other():
    have, documented = cli_options(), documented_cli()
    assert set(have) == set(documented), (set(have) ^ set(documented))
    for sub in have:
        assert have[sub] == documented[sub], (sub, "undocumented:", have[sub] - documented[sub],
                                              "not options:", documented[sub] - have[sub])


def test_cli_help_is_parsed():
    # the help parse finds options that are known to exist, so the test above can fail
    options = cli_options()
    assert {"--method", "--resume", "-q", "--quiet", "scene"} <= options["run"]
    assert {"test", "--out", "--name"} <= options["identify"]


# --- the API pages -----------------------------------------------------------------------

def test_api_pages_name_every_public_name():
    top = (API / "decm_fast.md").read_text(encoding="utf-8")
    missing = [n for n in decm_fast.__all__ if f"decm_fast.{n}" not in top]
    assert not missing, f"decm_fast names the API page does not list: {missing}"
    for sub in SUBPACKAGES:
        page = (API / f"{sub}.md").read_text(encoding="utf-8")
        assert f".. automodule:: decm_fast.{sub}\n   :members:" in page, sub
        assert importlib.import_module(f"decm_fast.{sub}").__all__, sub
    # the names the top page sends to a subpackage are that subpackage's
    for sub, name in re.findall(r"decm_fast\.([a-z]+)\.([A-Za-z_]+)", top):
        assert name in importlib.import_module(f"decm_fast.{sub}").__all__, (sub, name)


# --- the build ---------------------------------------------------------------------------

# Warnings from docstrings in files that this tree's docs do not own, by (file, text): each is
# a docstring that is valid for the code but not for Sphinx. Remove an entry when its
# docstring is mended; an entry that no longer occurs fails the test, so the list only shrinks.
@pytest.mark.slow
def test_docs_build_without_warnings(tmp_path):
    # offline (no intersphinx), every warning an error: a docstring that renders wrongly,
    # a broken cross-reference or an API name that moved fails here
    warnings = tmp_path / "warnings.txt"
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q",
           "-w", str(warnings), str(DOCS), str(tmp_path / "html")]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)
    lines = [ln for ln in warnings.read_text().splitlines() if "WARNING" in ln or "ERROR" in ln]
    assert not lines, "sphinx-build warned:\n" + "\n".join(lines) + done.stderr[-4000:]
    assert done.returncode == 0, done.stderr[-4000:]
    assert (tmp_path / "html" / "index.html").is_file(), done.stderr[-4000:]


# --- the README ---------------------------------------------------------------------------

QUICKSTART = """## Quickstart

```bash
bash scripts/setup.sh && .venv/bin/decm demo --out out/demo
bash scripts/setup.sh && .venv/bin/python -m pytest
```
"""


def test_readme_starts_with_the_two_commands():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert text.split("\n", 2)[2].startswith(QUICKSTART)
    assert len(text.splitlines()) <= 220
    for link in re.findall(r"\]\((docs/[^)#]+)", text):
        assert (ROOT / link).exists(), link
