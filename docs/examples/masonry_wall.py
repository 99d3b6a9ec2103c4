"""A small running-bond wall with Mohr-Coulomb joints, pre-compressed and sheared by its top."""

import decm_fast as d


def main():
    wall = d.Masonry(brick=(0.21, 0.052), joint=0.01, courses=3, length=2.0, beam=0.1,
                     beam_material="steel", kind="cohesive", friction=0.75, cohesion=0.1e6,
                     tensile_strength=0.05e6)
    scene = wall.scene(   # the grid of half bricks, the beams and the joints come from the wall
        mesh=d.MeshOptions(size=0.03), analysis=d.Analysis(thickness=0.1),
        materials={"brick": d.Material(E=1.67e10, nu=0.15), "steel": d.Material(E=2e11, nu=0.3)},
        elements=d.Elements(material="brick"),
        supports=(d.Support(edge="bottom", fix=("x", "y")),),
        loads=(d.Load(kind="traction", edge="top", value=(0.0, -0.3e6), constant=True),
               d.Load(kind="displacement", edge="top", value={"x": 2e-4})),
        steps=d.Steps(8),
        solver=d.SolverOptions(method="monolithic", contact="newton", max_cycles=20000))
    result = d.solve(scene)
    H = result.reaction_resultants()["top"][0]
    counts = result.step_table()[-1]["counts"]
    print(f"{scene.grid.rows} x {scene.grid.cols} half bricks; H = {H / 1e3:.2f} kN at the "
          f"end, {counts['debonded']} pairs debonded, {counts['slip']} slipping")
    return H, counts["debonded"]


if __name__ == "__main__":
    main()
