"""Identification of an effective law from a uniaxial compression test (``decm identify``)."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from decm_fast import Law, Material, SceneError, scene_from_dict
from decm_fast.cli import main
from decm_fast.scene import Identification, identify

ROOT = Path(__file__).resolve().parent.parent
LAWS = ROOT / "scenes" / "laws"
SHIPPED_CSV = LAWS / "synthetic_concrete.csv"
SHIPPED_TOML = LAWS / "synthetic_concrete_law.toml"
E_CI = 33.6e9

# a known effective law (concave from (0, 0): sigma = E eps / (1 + eps / e0), its secant
# modulus E / (1 + eps / e0) falls) and a known damage D = 0.6 (eps / eps_max)^2
E_KNOWN, E0 = 30e9, 2e-3
STRAINS = np.linspace(0.0, 3e-3, 31)


def known_law(eps):
    return E_KNOWN * eps / (1.0 + eps / E0)


def known_damage(eps):
    return 0.6 * (eps / STRAINS[-1]) ** 2


def write_csv(path: Path, header: str, rows) -> Path:
    lines = [header] + [",".join(c if isinstance(c, str) else repr(float(c)) for c in r)
                        for r in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def known_rows(strains=STRAINS):
    """(V/V0, strain, sigma_bar): the columns in another order than the docs list them."""
    d = known_damage(strains)
    return [(1.0 - di, e, s * (1.0 - di)) for e, s, di in zip(strains, known_law(strains), d)]


def load_generator():
    spec = importlib.util.spec_from_file_location("make_synthetic_concrete",
                                                  LAWS / "make_synthetic_concrete.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# (a) a known law and a known D come back


@pytest.mark.parametrize("first", [0, 1], ids=["origin-row", "origin-added"])
def test_known_law_is_recovered(tmp_path, first):
    strains = STRAINS[first:]
    path = write_csv(tmp_path / "test.csv", "V/V0, strain ,sigma_bar", known_rows(strains))
    ident = identify(path)
    assert isinstance(ident, Identification)
    np.testing.assert_array_equal(ident.strain, STRAINS)
    np.testing.assert_allclose(ident.sigma_eff[1:], known_law(STRAINS[1:]), rtol=1e-10, atol=0)
    assert ident.sigma_eff[0] == 0.0
    np.testing.assert_allclose(ident.damage, known_damage(STRAINS), rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(ident.area_ratio, 1.0 - known_damage(STRAINS), rtol=1e-10)
    exact_E = known_law(STRAINS[1]) / STRAINS[1]  # the first segment's slope
    assert ident.E == pytest.approx(exact_E, rel=1e-10)
    assert ident.E == pytest.approx(E_KNOWN / (1 + STRAINS[1] / E0), rel=1e-10)
    # the data rows as a user counts them; 0 is the origin identify added
    expected = range(len(STRAINS)) if first else range(1, len(STRAINS) + 1)
    assert ident.row.tolist() == list(expected)
    assert ident.monotone and ident.flaws == ()
    law = ident.law()
    np.testing.assert_allclose(law(STRAINS[1:]), known_law(STRAINS[1:]), rtol=1e-10)
    Material(E=ident.E, nu=0.2, law=law)


def test_rows_and_file_agree(tmp_path):
    rows = known_rows()
    path = write_csv(tmp_path / "t.csv", "V/V0,strain,sigma_bar", rows)
    a, b = identify(path), identify([("V/V0", "strain", "sigma_bar"), *rows])
    for name in ("row", "strain", "sigma_bar", "damage", "area_ratio", "sigma_eff"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.E == b.E and a.source == "t.csv" and b.source == "<rows>"


def test_comments_aliases_and_extra_columns(tmp_path):
    rows = [(e, s, v, "x") for v, e, s in known_rows()]
    text = write_csv(tmp_path / "a.csv", "eps_bar,sigma_bar,V/V0,note", rows).read_text()
    path = tmp_path / "b.csv"
    path.write_text("# SYNTHETIC\n\n# more\n" + text.replace("\n", "\n\n", 3))
    ident = identify(path)
    np.testing.assert_allclose(ident.sigma_eff[1:], known_law(STRAINS[1:]), rtol=1e-10)
    assert ident.row[-1] == len(STRAINS)  # comment and blank lines are not rows


def test_arrays_are_read_only():
    ident = identify(SHIPPED_CSV)
    with pytest.raises(ValueError):
        ident.sigma_eff[1] = 0.0


# (b) the shipped synthetic test


def test_shipped_csv_identifies_to_an_accepted_law():
    ident = identify(SHIPPED_CSV)
    assert ident.monotone, ident.flaws
    Material(E=ident.E, nu=0.2, law=ident.law())
    # the curve's slope is E_ci at 0 only; its first point at 1e-5 gives E 0.05 % below
    assert ident.E == pytest.approx(E_CI, rel=1e-3) and ident.E < E_CI
    # fib MC2010: the average peak is f_cm at eps_c1
    assert ident.peak_average == pytest.approx((38e6, 2.3e-3), rel=1e-12)
    # the effective law does not soften: its peak is its last point
    assert ident.peak_effective[1] == ident.strain[-1]
    assert np.all(np.diff(ident.sigma_eff) > 0)


def test_shipped_toml_is_current():
    ident = identify(SHIPPED_CSV)
    assert SHIPPED_TOML.read_text(encoding="utf-8") == ident.to_toml("concrete")


def test_shipped_csv_is_what_its_generator_writes():
    assert load_generator().csv_text() == SHIPPED_CSV.read_text(encoding="utf-8")


def test_shipped_toml_builds_a_scene():
    table = tomllib.loads(SHIPPED_TOML.read_text())["materials"]["concrete"]
    assert set(table) == {"E", "law"}  # nu is not identified
    data = tomllib.loads((ROOT / "scenes" / "paper_1x3.toml").read_text())
    data["materials"] = {"matrix": {**table, "nu": 0.2}}
    scene = scene_from_dict(data)
    mat = scene.materials["matrix"]
    ident = identify(SHIPPED_CSV)
    assert mat.E == ident.E and mat.law.stress == tuple(ident.sigma_eff)  # round trip exact
    assert mat.nonlinear


# (c) bad CSVs

GOOD = [(1e-4, 3e6, 0.99), (2e-4, 5.9e6, 0.98), (3e-4, 8.5e6, 0.96)]
HEADER = "strain,sigma_bar,V/V0"


def bad(row: int, col: int, value: str):
    rows = [[repr(x) for x in r] for r in GOOD]
    rows[row - 1][col] = value
    return rows


@pytest.mark.parametrize("rows, key", [
    (bad(2, 2, "1.01"), "row 2, V/V0"),
    (bad(3, 2, "0"), "row 3, V/V0"),
    (bad(3, 2, "-0.5"), "row 3, V/V0"),
    (bad(2, 1, "nan"), "row 2, sigma_bar"),
    (bad(2, 1, "inf"), "row 2, sigma_bar"),
    (bad(3, 0, "abc"), "row 3, strain"),
    (bad(1, 2, ""), "row 1, V/V0"),
    (bad(2, 0, "1e-4"), "row 2, strain"),  # equal to row 1: not increasing
    (bad(3, 0, "1.5e-4"), "row 3, strain"),  # decreasing
    (bad(2, 1, "-5e6"), "row 2, sigma_bar"),
    (bad(2, 0, "-1e-4"), "row 2, strain"),
    (bad(1, 0, "0"), "row 1, sigma_bar"),  # a first row at strain 0 bears no stress
    ([["0", "0", "0.9"], *bad(1, 0, "1e-4")], "row 1, V/V0"),  # ... and has no damage
    ([r[:2] if i == 1 else r for i, r in enumerate(bad(1, 0, "1e-4"))], "row 2, V/V0"),
], ids=["V/V0>1", "V/V0=0", "V/V0<0", "nan", "inf", "word", "empty", "equal-strain",
        "decreasing-strain", "negative-stress", "negative-strain", "origin-stress",
        "origin-damage", "short-row"])
def test_bad_cell_names_row_and_column(tmp_path, rows, key):
    path = write_csv(tmp_path / "bad.csv", HEADER, rows)
    with pytest.raises(SceneError) as e:
        identify(path)
    assert e.value.key == key
    row, column = key.split(", ")
    assert row in str(e.value) and column in str(e.value)
    assert "line" in str(e.value)  # and where it is in the file
    with pytest.raises(SceneError):  # the same from rows
        identify([HEADER.split(","), *rows])


def test_row_numbers_skip_comments(tmp_path):
    path = tmp_path / "c.csv"
    path.write_text("# comment\nstrain,sigma_bar,V/V0\n\n1e-4,3e6,1\n# mid\n2e-4,x,1\n")
    with pytest.raises(SceneError) as e:
        identify(path)
    assert e.value.key == "row 2, sigma_bar" and "(line 6 of the file)" in str(e.value)


@pytest.mark.parametrize("column", ["sigma_bar", "strain", "V/V0"])
def test_missing_column(tmp_path, column):
    names = [c for c in HEADER.split(",") if c != column] + ["other"]
    path = write_csv(tmp_path / "m.csv", ",".join(names), GOOD)
    with pytest.raises(SceneError) as e:
        identify(path)
    assert e.value.key == column and e.value.value == names
    assert "is missing" in str(e.value)


def test_column_named_twice(tmp_path):
    path = write_csv(tmp_path / "d.csv", "strain,sigma_bar,V/V0,eps_bar", [r + (1.0,)
                                                                         for r in GOOD])
    with pytest.raises(SceneError, match="twice") as e:
        identify(path)
    assert e.value.key == "strain"


@pytest.mark.parametrize("text, why", [
    ("", "is empty"),
    ("# only a comment\n\n", "is empty"),
    (HEADER + "\n", "0 data row"),
    (HEADER + "\n1e-4,3e6,0.99\n", "1 data row"),
], ids=["empty", "comments-only", "header-only", "one-row"])
def test_too_little_data(tmp_path, text, why):
    path = tmp_path / "few.csv"
    path.write_text(text)
    with pytest.raises(SceneError, match=why) as e:
        identify(path)
    assert e.value.key == "<file>"


def test_unreadable_files(tmp_path):
    cases = {tmp_path / "none.csv": "no such file", tmp_path: "is a folder"}
    latin = tmp_path / "latin.csv"
    latin.write_bytes(HEADER.encode() + b"\n1e-4,3e6,0.99\xe9\n2e-4,5e6,0.98\n")
    cases[latin] = "not UTF-8"
    for path, why in cases.items():
        with pytest.raises(SceneError, match=why) as e:
            identify(path)
        assert e.value.key == "<file>" and e.value.value == str(path)


def test_non_monotone_law_names_the_first_bad_row(tmp_path):
    # row 3's sigma_eff = 4.4e6 / 0.8 = 5.5e6 Pa is below row 2's 4.2e6 / 0.75 = 5.6e6 Pa;
    # row 5's secant modulus 1e7 / 5e-4 = 2e10 exceeds row 4's 7e6 / 4e-4 = 1.75e10 Pa
    rows = [(1e-4, 3e6, 1.0), (2e-4, 4.2e6, 0.75), (3e-4, 4.4e6, 0.8), (4e-4, 7e6, 1.0),
            (5e-4, 1e7, 1.0)]
    path = write_csv(tmp_path / "nm.csv", HEADER, rows)
    ident = identify(path)  # not an error yet: the flaws are reported
    assert not ident.monotone
    assert [(f.row, f.problem) for f in ident.flaws] == [(3, "stress does not rise"),
                                                         (5, "secant modulus grows")]
    assert ident.flaws[0].strain == 3e-4
    for call in (ident.law, lambda: ident.to_toml("x")):
        with pytest.raises(SceneError) as e:
            call()
        assert e.value.key == "row 3, sigma_eff"
        text = str(e.value)
        assert "row 3" in text and "sigma_bar" in text and "V/V0" in text
        assert "not strictly increasing" in text and "2 flawed rows" in text


def test_secant_growth_on_the_second_segment():
    # the first segment's slope 3e10 (E) is below the secant 3.5e10 at row 2
    ident = identify([("strain", "sigma_bar", "V/V0"), (1e-4, 3e6, 1.0), (2e-4, 6.3e6, 0.9)])
    assert [(f.row, f.problem) for f in ident.flaws] == [(2, "secant modulus grows")]
    with pytest.raises(SceneError, match="secant modulus grows") as e:
        ident.law()
    assert e.value.key == "row 2, sigma_eff"


@pytest.mark.parametrize("seed", range(6))
def test_flaws_agree_with_law(seed):
    """identify flags a point exactly where Law would reject the points."""
    rng = np.random.default_rng(seed)
    n = 12
    strain = np.cumsum(rng.uniform(1e-5, 2e-4, n))
    sigma_eff = 3e10 * strain * np.cumprod(rng.uniform(0.9, 1.02, n))
    ratio = rng.uniform(0.5, 1.0, n)
    rows = [("strain", "sigma_bar", "V/V0")] + [(e, s * v, v) for e, s, v in
                                                 zip(strain, sigma_eff, ratio)]
    ident = identify(rows)
    try:
        Law(kind="effective", strain=tuple(ident.strain), stress=tuple(ident.sigma_eff))
        accepted = True
    except SceneError:
        accepted = False
    assert accepted == ident.monotone


# (d) the command line


def test_cli_writes_the_law(tmp_path, capsys):
    out = tmp_path / "sub" / "law.toml"
    assert main(["identify", str(SHIPPED_CSV), "--out", str(out), "--name", "c30"]) == 0
    assert out.read_text() == identify(SHIPPED_CSV).to_toml("c30")
    printed = capsys.readouterr().out
    assert "3.35938e+10 Pa" in printed and "monotone      yes" in printed
    assert "93.77 MPa" in printed and str(out) in printed
    assert sorted(p.name for p in out.parent.iterdir()) == ["law.toml"]  # no temp file left


def test_cli_default_name_is_the_csv_stem(tmp_path):
    out = tmp_path / "law.toml"
    assert main(["identify", str(SHIPPED_CSV), "--out", str(out)]) == 0
    assert "[materials.synthetic_concrete]" in out.read_text()


@pytest.mark.parametrize("rows, key", [
    ([(1e-4, 3e6, 1.0), (2e-4, 4.2e6, 0.75), (3e-4, 4.4e6, 0.8)], "row 3, sigma_eff"),
    ([(1e-4, 3e6, 1.0), (2e-4, 6.2e6, 1.2)], "row 2, V/V0"),
], ids=["non-monotone", "V/V0>1"])
def test_cli_writes_nothing_for_a_bad_test(tmp_path, capsys, rows, key):
    path = write_csv(tmp_path / "bad.csv", HEADER, rows)
    out = tmp_path / "out" / "law.toml"
    assert main(["identify", str(path), "--out", str(out)]) == 2
    assert not out.parent.exists()
    err = capsys.readouterr().err
    assert key in err and "nothing was written" in err
    # an existing file stays as it was
    out.parent.mkdir()
    out.write_text("old")
    assert main(["identify", str(path), "--out", str(out)]) == 2
    assert out.read_text() == "old" and [p.name for p in out.parent.iterdir()] == ["law.toml"]


def test_cli_out_is_a_folder(tmp_path, capsys):
    assert main(["identify", str(SHIPPED_CSV), "--out", str(tmp_path)]) == 2
    assert "nothing was written" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
