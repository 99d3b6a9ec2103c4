"""Run an experiment's scene and put its load curve beside the published one.

    .venv/bin/python bench/experiments/compare.py winkler_l_panel
    .venv/bin/python bench/experiments/compare.py petersson_beam --methods decm-fast

For each method (default: decm-fast, then monolithic, in one session) the scene
``bench/scenes/<name>.toml`` is solved as it is (material values as the sources give them,
nothing fitted), its load curve at the scene's control is written to
``bench/results/<name>_<method>.csv`` (m, N), and ``bench/results/<name>.md`` gets the peak,
the load at the end, the time and the iterations per step of each, against the experiment's
peak. ``bench/results/<name>.png`` overlays the runs on the experiment (:mod:`plot`).
A run that stops (a snap-back, non-convergence) is reported with the step and the reason,
and its curve up to there comes from the steps before it, solved again on their own (or
from up to two steps fewer, where that rerun stops too: near a failure the rescaled steps
can take another path).
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import decm_fast as d
from plot import overlay, read_curve

HERE = Path(__file__).resolve().parent
SCENES = HERE.parent / "scenes"
RESULTS = HERE.parent / "results"
LOG = logging.getLogger("bench.experiments")

EXPERIMENTS = {
    "winkler_l_panel": ("winkler_l_panel_series_A.csv",),
    "petersson_beam": ("petersson_beam_codeaster_reference.csv",),
}


@dataclass(frozen=True)
class Outcome:
    """One method's run of a scene: its curve (m, N), seconds, iterations per step, and
    why it stopped (empty when it reached the last step)."""

    method: str
    displacement: np.ndarray
    force: np.ndarray
    seconds: float
    iterations: tuple[int, ...]
    stopped: str
    cracks: int


def factors(scene) -> tuple[float, ...]:
    st = scene.steps
    return st.factors or tuple((k + 1) / st.count for k in range(st.count))


def truncated(scene, upto: int):
    """The scene's first ``upto`` steps as a scene of its own (the controls scaled)."""
    f = factors(scene)[:upto]
    last = f[-1]

    def scaled(ld):
        if ld.kind != "displacement" or ld.constant:
            return ld
        v = ld.value
        # a free component is None in the stored pair: give the imposed ones by name
        v = v if isinstance(v, dict) else {k: x for k, x in zip("xy", v) if x is not None}
        v = {k: x * last for k, x in v.items()}
        return dataclasses.replace(ld, value=v)

    return dataclasses.replace(scene, loads=tuple(scaled(ld) for ld in scene.loads),
                               steps=d.Steps(factors=tuple(x / last for x in f)))


def stopped_at(error: Exception) -> tuple[str, int]:
    """An error's first line and the steps done before the step it names (the errors name
    the step they stop at; 0 where none is named)."""
    line = str(error).split("\n")[0]
    at = re.search(r"step (\d+)", line)
    return line, int(at.group(1)) - 1 if at else 0


def attempt(scene, method: str):
    """The scene solved by ``method``: the result (None where it stopped), the error's first
    line ("" where none) and the steps done before it, and the scene as solved."""
    scene = dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, method=method))
    try:
        return d.solve(scene), "", 0, scene
    except d.DecmError as e:
        return (None, *stopped_at(e), scene)


def before_stop(scene, upto: int, label: str):
    """The result of the steps before a stop (``upto`` of them) on their own, or of up to
    two steps fewer; None where those stop too. The steps, rescaled to end at 1, round
    differently: near a failure the path can stop a step earlier."""
    for n in range(upto, max(upto - 3, 0), -1):
        try:
            return d.solve(truncated(scene, n))
        except d.DecmError as again:
            LOG.warning("%s: the first %d steps alone stopped too: %s", label, n,
                        str(again).split("\n")[0])
    return None


def run(scene, method: str) -> Outcome:
    t = time.perf_counter()
    res, stopped, upto, scene = attempt(scene, method)
    if res is None:
        LOG.warning("%s stopped: %s; the %d steps before, on their own", method, stopped,
                    upto)
        res = before_stop(scene, upto, method)
        if res is None:
            return Outcome(method, np.zeros(0), np.zeros(0), time.perf_counter() - t, (),
                           stopped, 0)
    seconds = time.perf_counter() - t
    c = res.load_curve()
    its = tuple(int(s["iterations"]) for s in res.step_table())
    return Outcome(method, np.asarray(c.displacement), np.asarray(c.load),
                   seconds, its, stopped, len(res.cracks))


def report(name: str, outcomes: list[Outcome], experiment) -> str:
    peak_e, at_e = experiment.peak
    lines = [f"# {name}: the run beside the experiment\n",
             f"`bench/scenes/{name}.toml` as it is (the sources' material values, nothing "
             f"fitted), solved by each method in one session on this machine. Experiment: "
             f"`bench/experiments/{experiment.path.name}`, peak {peak_e:.3f} kN at "
             f"{at_e:.3f} mm. Seconds: the run to where it stopped plus the reruns of the steps "
             f"before it.\n",
             "| method | steps | peak (kN) | at (mm) | peak / experiment's | last (kN) at (mm) "
             "| iterations per step (max, median) | cracks | seconds | stopped |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for o in outcomes:
        if not len(o.force):
            lines.append(f"| {o.method} | 0 | - | - | - | - | - | - | {o.seconds:.1f} | "
                         f"{o.stopped} |")
            continue
        i = int(np.argmax(o.force))
        its = np.asarray(o.iterations)
        lines.append(
            f"| {o.method} | {len(o.force)} | {o.force[i] / 1e3:.3f} | "
            f"{o.displacement[i] * 1e3:.3f} | {o.force[i] / 1e3 / peak_e:.3f} | "
            f"{o.force[-1] / 1e3:.3f} at {o.displacement[-1] * 1e3:.3f} | "
            f"{its.max()}, {int(np.median(its))} | {o.cracks} | {o.seconds:.1f} | "
            f"{o.stopped or '-'} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("name", choices=sorted(EXPERIMENTS))
    p.add_argument("--methods", nargs="+", default=["decm-fast", "monolithic"])
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    scene = d.load_scene(SCENES / f"{a.name}.toml")
    experiment = read_curve(HERE / EXPERIMENTS[a.name][0])
    outcomes = []
    for method in a.methods:
        o = run(scene, method)
        outcomes.append(o)
        path = RESULTS / f"{a.name}_{method}.csv"
        with path.open("w") as f:
            f.write(f"# {a.name}, {method}: the load curve at the scene's control\n"
                    "u_m,F_N\n")
            for u, F in zip(o.displacement, o.force):
                f.write(f"{u:.9e},{F:.9e}\n")
    (RESULTS / f"{a.name}.md").write_text(report(a.name, outcomes, experiment))
    overlay(RESULTS / f"{a.name}_{a.methods[0]}.csv",
            [HERE / e for e in EXPERIMENTS[a.name]], RESULTS / f"{a.name}.png",
            title=f"{a.name}: {a.methods[0]} against the experiment")
    print((RESULTS / f"{a.name}.md").read_text())


if __name__ == "__main__":
    main()
