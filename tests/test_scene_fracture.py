"""The scene keys of crack propagation: strengths, ``[fracture]``, ``[[cracks]]`` and inclusion
bonds. Valid input here; each refused input has its file in ``tests/malformed/``."""

import math

import pytest

from decm_fast.scene import (
    Bond,
    Crack,
    Fracture,
    Grid,
    Inclusion,
    Load,
    Material,
    MeshOptions,
    Scene,
    SceneError,
    Support,
    load_scene,
    scene_from_dict,
    scene_to_dict,
)

CONCRETE = Material(E=30e9, nu=0.2, f_t=3e6, f_c=30e6, G_F=100.0)


def scene(materials=None, size=(0.5, 0.5), inclusions=(), **kw):
    """A 2 x 2 grid of 0.5 m elements (domain 1 m x 1 m), fixed at the bottom."""
    return Scene(grid=Grid(2, 2, size=size), mesh=MeshOptions(size=0.1),
                 materials=materials or {"matrix": CONCRETE}, inclusions=inclusions,
                 supports=[Support(edge="bottom")],
                 loads=[Load(kind="traction", edge="top", value=(0.0, 1e6))], **kw)


def test_defaults():
    f = Fracture()
    assert (f.direction, f.tip_radius, f.polygon, f.increment, f.max_increments,
            f.crack_friction, f.nucleation) == ("pole", None, 12, None, 50, 0.6, True)
    m = Material(E=1e9, nu=0.3)
    assert (m.f_t, m.f_c, m.G_F) == (None, None, None)
    assert not m.crackable and m.characteristic_length is None
    assert CONCRETE.crackable
    s = scene()
    assert s.fracture is None and s.cracks == ()


def test_material_stays_hashable_and_distinct():
    weak = Material(E=30e9, nu=0.2, f_t=2e6, f_c=30e6, G_F=100.0)
    assert CONCRETE != weak
    assert len({CONCRETE, weak, Material(E=30e9, nu=0.2, f_t=3e6, f_c=30e6, G_F=100.0)}) == 2


def test_radius_from_fracture_energy():
    # E = 30 GPa, f_t = 3 MPa, G_F = 100 N/m (cracks.md section 3)
    assert CONCRETE.characteristic_length == pytest.approx(1 / 3)
    hoop, pole = Fracture(direction="hoop"), Fracture(direction="pole")
    # both rules share the onset check, the largest sigma_1 on the polygon: g = 1.299
    assert hoop.tip_factor == pole.tip_factor == pytest.approx(1.299, abs=1e-3)
    assert hoop.radius(CONCRETE) == pole.radius(CONCRETE) == pytest.approx(0.0895, abs=5e-5)
    # the implied toughness is the material's: f_t sqrt(2 pi r) / g = sqrt(E G_F)
    for f in (hoop, pole):
        K = CONCRETE.f_t * math.sqrt(2 * math.pi * f.radius(CONCRETE)) / f.tip_factor
        assert K == pytest.approx(math.sqrt(CONCRETE.E * CONCRETE.G_F))


def test_radius_given_and_missing():
    assert Fracture(tip_radius=0.02).radius(CONCRETE) == 0.02
    with pytest.raises(SceneError) as info:
        Fracture().radius(Material(E=30e9, nu=0.2, f_t=3e6, f_c=30e6))
    assert info.value.key == "tip_radius"


def test_step():
    assert Fracture().step(0.04) == pytest.approx(0.02)
    assert Fracture(increment=0.005).step(0.04) == 0.005


@pytest.mark.parametrize("n", [6, 72])
def test_polygon_bounds_accepted(n):
    assert Fracture(polygon=n).polygon == n


@pytest.mark.parametrize("kw, key", [
    ({"polygon": 73}, "polygon"), ({"polygon": 12.0}, "polygon"), ({"polygon": True}, "polygon"),
    ({"max_increments": 0}, "max_increments"), ({"crack_friction": -0.1}, "crack_friction"),
    ({"increment": 0.0}, "increment"), ({"nucleation": 1}, "nucleation"),
    ({"direction": "MTS"}, "direction"), ({"tip_radius": math.inf}, "tip_radius"),
])
def test_fracture_refuses(kw, key):
    with pytest.raises(SceneError) as info:
        Fracture(**kw)
    assert info.value.key == key


def test_crack_and_bond():
    c = Crack(start=[0.1, 0.0], end=[0.1, 0.3])
    assert c.start == (0.1, 0.0) and c.length == pytest.approx(0.3)
    b = Bond(f_t=1e6)
    assert (b.f_t, b.f_c, b.G_F) == (1e6, None, None)
    with pytest.raises(SceneError, match="must be positive"):
        Bond(f_t=1e6, G_F=0.0)
    with pytest.raises(SceneError, match="is required"):
        Bond(f_t=None, f_c=1e7)
    with pytest.raises(SceneError, match="must be a Bond"):
        Inclusion(shape="circle", center=(0.25, 0.25), radius=0.1, material="matrix",
                  bond={"f_t": 1e6})


def test_only_a_bond_can_crack():
    inc = Inclusion(shape="circle", center=(0.25, 0.25), radius=0.1, material="stiff",
                    bond=Bond(f_t=1e6), elements=[(0, 0)])
    s = scene(materials={"matrix": Material(E=30e9, nu=0.2), "stiff": Material(E=60e9, nu=0.2)},
              inclusions=[inc], fracture=Fracture(tip_radius=0.02))
    assert s.inclusions[0].bond.f_t == 1e6


@pytest.mark.parametrize("kw, message", [
    ({"fracture": Fracture(tip_radius=0.02, increment=0.03)},
     "fracture.increment = 0.03: is larger than the tip radius r = 0.02 m (fracture.tip_radius)"),
    ({"fracture": Fracture(tip_radius=1.0)},
     "fracture.tip_radius = 1.0: must be smaller than the smaller side of the domain (1 m)"),
    ({"cracks": [Crack(start=(0.5, 0.2), end=(0.5, 0.2))]}, "cracks[0].end = [0.5, 0.2]: is the "
     "crack's start"),
    ({"cracks": [Crack(start=(0.5, 0.0), end=(0.5, 0.2)), Crack(start=(-0.1, 0.5),
                                                                 end=(0.2, 0.5))]},
     "cracks[1].start = [-0.1, 0.5]: lies outside the domain [0, 1] x [0, 1]"),
    ({"fracture": {"direction": "pole"}}, "fracture = {'direction': 'pole'}: must be a Fracture"),
    ({"cracks": [((0, 0), (1, 1))]}, "cracks[0] = [[0, 0], [1, 1]]: must be a Crack"),
])
def test_scene_cross_checks(kw, message):
    with pytest.raises(SceneError) as info:
        scene(**kw)
    assert str(info.value).startswith(message)


def test_cracks_on_the_domain_edge_are_inside():
    s = scene(cracks=[Crack(start=(0.5, 0.0), end=(0.5, 0.1)),
                      Crack(start=(0.0, 1.0), end=(1.0, 1.0 + 1e-12))])
    assert len(s.cracks) == 2


def test_radius_per_material_and_smallest_for_increment():
    weak = Material(E=30e9, nu=0.2, f_t=3e6, f_c=30e6, G_F=10.0)  # r = 8.95 mm (pole)
    f = Fracture(increment=0.009)
    with pytest.raises(SceneError) as info:
        scene(materials={"matrix": CONCRETE, "weak": weak}, fracture=f)
    assert str(info.value).startswith("fracture.increment = 0.009: is larger than the tip "
                                      "radius r = 0.00895 m (material 'weak', from G_F)")
    s = scene(materials={"matrix": CONCRETE, "weak": weak}, fracture=Fracture(increment=0.004))
    assert s.fracture.step(s.fracture.radius(weak)) == 0.004


SCENE = '''
name = "fracture_round_trip"

[grid]
rows = 2
cols = 2
size = [0.5, 0.5]

[mesh]
size = 0.1

[materials]
matrix = { E = 3.0e10, nu = 0.2, f_t = 3.0e6, f_c = 3.0e7, G_F = 100.0 }
stiff = { E = 6.0e10, nu = 0.2 }

[[inclusions]]
shape = "circle"
center = [0.25, 0.25]
radius = 0.1
material = "stiff"
bond = { f_t = 1.5e6, f_c = 2.0e7, G_F = 40.0 }

[[supports]]
edge = "bottom"

[[loads]]
kind = "displacement"
edge = "top"
value = { y = 1e-4 }

[fracture]
direction = "hoop"
tip_radius = 0.04
polygon = 24
increment = 0.01
max_increments = 20
crack_friction = 0.3
nucleation = false

[[cracks]]
start = [0.0, 0.5]
end = [0.2, 0.5]

[[cracks]]
start = [1.0, 0.25]
end = [0.9, 0.3]
'''


def test_round_trip_every_new_key(tmp_path):
    path = tmp_path / "fracture_round_trip.toml"
    path.write_text(SCENE)
    s = load_scene(path)
    f = s.fracture
    assert (f.direction, f.tip_radius, f.polygon, f.increment, f.max_increments,
            f.crack_friction, f.nucleation) == ("hoop", 0.04, 24, 0.01, 20, 0.3, False)
    assert s.materials["matrix"].G_F == 100.0 and s.materials["stiff"].f_t is None
    assert s.inclusions[0].bond == Bond(f_t=1.5e6, f_c=2e7, G_F=40.0)
    assert s.cracks[1] == Crack(start=(1.0, 0.25), end=(0.9, 0.3))
    d = scene_to_dict(s)
    assert d["fracture"]["nucleation"] is False
    assert d["cracks"] == [{"start": [0.0, 0.5], "end": [0.2, 0.5]},
                           {"start": [1.0, 0.25], "end": [0.9, 0.3]}]
    assert d["inclusions"][0]["bond"] == {"f_t": 1.5e6, "f_c": 2e7, "G_F": 40.0}
    assert "f_t" not in d["materials"]["stiff"]
    assert d["loads"][0]["value"] == {"y": 1e-4}
    assert "widths" not in d["grid"]
    assert scene_from_dict(d, name=s.name) == s


def test_round_trip_without_fracture():
    s = scene()
    d = scene_to_dict(s)
    assert "fracture" not in d and d["cracks"] == []
    assert scene_from_dict(d, name=s.name) == s


def test_tip_radius_checked_when_only_bonds_crack():
    inc = Inclusion(shape="circle", center=(0.25, 0.25), radius=0.1, material="stiff",
                    bond=Bond(f_t=1e6), elements=[(0, 0)])
    mats = {"matrix": Material(E=30e9, nu=0.2), "stiff": Material(E=60e9, nu=0.2)}
    for f, message in ((Fracture(tip_radius=1.5), "fracture.tip_radius = 1.5: must be smaller"),
                       (Fracture(tip_radius=0.02, increment=0.05),
                        "fracture.increment = 0.05: is larger than the tip radius r = 0.02 m")):
        with pytest.raises(SceneError) as info:
            scene(materials=mats, inclusions=[inc], fracture=f)
        assert str(info.value).startswith(message)
