"""A wall of brittle joints whose bricks crack, pushed until its bed joint slides: the
softening settle solves the closed faces' slipping forces with their normal forces
(``decm_fast/contact/face_contact.py``).

The Eindhoven wall J4D of ``bench/scenes/eindhoven_J4D_cracking.toml`` (bricks that crack
anywhere with cohesive faces) with brittle Mohr-Coulomb joints instead of softening ones
(no ``G_F``, ``G_F_II``, joint stiffness or residual friction), a 50 mm mesh, pushed
sideways to 0.3 mm in six steps under its 29.7 kN. Its joints break in a cascade and the
wall then slides on a bed joint at the friction limit, mu N = 0.75 x 29.7 kN. With the
faces' contact a penalty (before), the released pairs slipping at the friction limit had no
shear stiffness in the Newton step, which slid them past the stick band: the run stopped in
step 4 (past factor 0.516, the step cut to 1/64); on the 30 mm mesh to 1 mm in 20 steps it
stopped in step 5 and now runs all 20 steps at mu N (374 s).

The same wall with Lourenco and Rots' potential mid-brick cracks (``[masonry] brick_crack``
of ``bench/scenes/eindhoven_J4D.toml``) instead of cracks anywhere: refused beside brittle
joints until the closed faces' exact contact, since it stopped in step 5 as well.
"""

from pathlib import Path

import numpy as np

import decm_fast as d

SCENES = Path(__file__).parent.parent / "bench" / "scenes"
SCENE = SCENES / "eindhoven_J4D_cracking.toml"
SOFTENING_KEYS = ("G_F", "G_F_II", "stiffness", "residual_friction")


def brittle_wall(tmp_path: Path, scene: Path = SCENE, steps: int = 6) -> d.Scene:
    """The scene's text with the joints' softening keys taken out, the push of the module
    docstring in ``steps`` steps, the direct displacement control."""
    lines, section = [], None
    for line in scene.read_text().splitlines():
        if line.startswith("["):
            section = line.strip()
        key = line.split("=")[0].strip()
        if section == "[masonry]" and key in SOFTENING_KEYS:
            continue
        if section == "[steps]" and key == "control":
            continue
        lines.append({"count = 3000": f"count = {steps}", "value = { x = 4.0e-3 }":
                      "value = { x = 3.0e-4 }", "size = 0.03": "size = 0.05"}.get(line, line))
    path = tmp_path / f"brittle_{scene.name}"
    path.write_text("\n".join(lines))
    return d.load_scene(path)


def test_a_brittle_wall_whose_bricks_crack_slides_at_the_friction_limit(tmp_path):
    scene = brittle_wall(tmp_path)
    assert scene.interfaces and all(i.G_F is None for i in scene.interfaces)  # brittle
    res = d.solve(scene)
    H = np.abs(res.load_curve().load)
    assert len(H) == 6  # every step
    mu_N = 0.75 * 29.7e3
    assert H.max() <= mu_N * (1 + 1e-3)  # no more than friction once the joints broke
    # it slides at mu N by the last steps. Measured: 17.17, 21.27 kN while the joints
    # break, then by decm-fast 18.64, 21.70, 22.275, 22.275 kN, by the monolithic method
    # 22.275 from the third step (before the pair system's solves were refined, decm-fast
    # too): the brittle cascade's path between the two methods' round-off is not unique
    assert np.abs(H[-2:] - mu_N).max() < 1e-3 * mu_N
    assert H[0] < H[1]


def test_potential_brick_cracks_beside_brittle_joints_slide_at_the_friction_limit(tmp_path):
    scene = brittle_wall(tmp_path, SCENES / "eindhoven_J4D.toml", steps=3)
    # the bed and head joints brittle, the brick cracks (f_t = 2 MPa) softening
    assert [i.G_F for i in scene.interfaces] == [None, None, 80.0]
    res = d.solve(scene)
    H = np.abs(res.load_curve().load)
    assert len(H) == 3
    mu_N = 0.75 * 29.7e3
    # measured 21.27, 22.275, 22.275 kN
    assert H.max() <= mu_N * (1 + 1e-3)
    assert np.abs(H[1:] - mu_N).max() < 1e-3 * mu_N
