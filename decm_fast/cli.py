"""Command line: ``decm run SCENE.toml --out DIR``, ``decm demo``, ``decm check SCENE.toml``,
``decm identify TEST.csv --out LAW.toml``.

The CLI owns the terminal: it configures logging, shows progress on a TTY, and prints the
final table. The library itself only logs.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import time
from pathlib import Path

from . import (
    SOLVERS,
    DecmError,
    SceneError,
    load_scene,
    shipped_scene,
    solve,
)
from .analysis import compare_with_monolithic
from .analysis.checkpoint import Checkpoint
from .scene.identify import RULE, identify
from .scene.options import CHECK_DOFS, SECANT_OPTIONS
from .solvers import parallel

DEMO_SCENE = "paper_3x3_inclusions"
EXIT_SCENE, EXIT_CONVERGENCE = 2, 3


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="decm", description="Discrete Element Cell Method solver")
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("--method", choices=tuple(SOLVERS), help="override [solver] method: "
                        + "; ".join(f"{n}: {c.description}" for n, c in SOLVERS.items()))
        sp.add_argument("--tol", type=float, help="override [solver] tol")
        sp.add_argument("--max-cycles", type=int, help="override [solver] max_cycles")
        sp.add_argument("--secant", choices=SECANT_OPTIONS, help="override [solver] secant "
                        "(effective laws): refactorize the changed elements, initial "
                        "stiffness, or CG on the frozen elastic preconditioner")
        which = sp.add_mutually_exclusive_group()
        which.add_argument("--check", action="store_true",
                           help="compare a decm solve with the monolithic one on the same mesh "
                                f"(by default only below {CHECK_DOFS:,} DOFs)")
        which.add_argument("--no-check", action="store_true",
                           help="never compare with the monolithic solve")
        sp.add_argument("--resume", nargs="?", const="", default=None, metavar="DIR",
                        help="continue a run stopped mid-way from DIR/.checkpoint (every load "
                             "step of a run with several is checkpointed there): with DIR "
                             "alone the scene is the one saved there")
        sp.add_argument("--no-figures", action="store_true", help="write no PNG figures")
        sp.add_argument("--quiet", "-q", action="store_true", help="no progress, no log lines")
        sp.add_argument("--verbose", "-v", action="store_true", help="debug log lines")

    r = sub.add_parser("run", help="solve a scene file and write the results")
    r.add_argument("scene", nargs="?", help="TOML scene file (not with --resume DIR)")
    r.add_argument("--out", help="output folder (required but with --resume DIR)")
    common(r)
    d = sub.add_parser("demo", help="the paper's 3x3 array with round stiff inclusions, "
                       "under the shear point load (Section 3.2)")
    d.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    common(d)
    c = sub.add_parser("check", help="validate a scene file without solving")
    c.add_argument("scene")
    i = sub.add_parser("identify", help="identify an effective law from a uniaxial compression "
                       "test (CSV columns sigma_bar, strain, V/V0; Section 2.3)")
    i.add_argument("test", help="CSV file of the test")
    i.add_argument("--out", required=True, help="TOML file to write (a [materials.NAME] table)")
    i.add_argument("--name", help="the material's name (default: the CSV's name)")
    return p


class _Progress:
    """A tqdm bar over the outer cycles when stderr is a terminal, else nothing."""

    def __init__(self, enabled: bool, total: int, tol: float):
        self.bar = None
        if enabled and sys.stderr.isatty():
            try:
                from tqdm import tqdm
            except ImportError:  # pragma: no cover - tqdm is in the [all] extra
                return
            self.bar = tqdm(total=total, desc="stabilisation", unit="cycle", leave=False)
        self.tol = tol

    def __call__(self, cycle: int, gap: float) -> None:
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(gap=f"{gap:.2e}", tol=f"{self.tol:.0e}")

    def close(self):
        if self.bar is not None:
            self.bar.close()


class _StepBar:
    """A tqdm bar over the time steps of an explicit run when stderr is a terminal."""

    def __init__(self, enabled: bool):
        self.bar = None
        self.done = 0
        if enabled and sys.stderr.isatty():
            try:
                from tqdm import tqdm
            except ImportError:  # pragma: no cover - tqdm is in the [all] extra
                return
            self.bar = tqdm(desc="explicit", unit="step", leave=False)

    def __call__(self, step: int, steps: int) -> None:
        if self.bar is not None:
            self.bar.total = steps
            self.bar.update(step - self.done)
        self.done = step

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _dynamic_table(result, out: Path) -> str:
    s = result.summary()
    rows = [("scene", result.scene.name), ("method", "explicit (central differences)"),
            ("DOFs", f"{s['dofs']:,}"),
            ("time step", f"dt {s['dt']:.6g} s = {s['dt_ratio']:.3f} of dt_crit "
                          f"{s['dt_crit']:.6g} s (omega_max {s['omega_max']:.6g} rad/s, "
                          f"{s['distinct_elements']} distinct elements)"
                          + (" FORCED above the stable step" if s["forced"] else "")),
            ("duration", f"{s['duration']:.6g} s, {s['frames']} frames"),
            ("umax", f"{s['max_displacement']:.6e} m")]
    rows += result.history.report()
    if "pairs" in s:
        p = s["pairs"]
        rows.append(("twin pairs", f"{p['count']} ({p['tied']} tied, {p['debonded']} debonded),"
                                   f" worst overlap {p['worst_overlap']:.2e} m"))
    rows.append(("time", ", ".join(f"{k} {v:.3g} s" for k, v in s["timings"].items())))
    rows.append(("written", str(out)))
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{w}}  {v}" for k, v in rows)


def _table(result, out: Path) -> str:
    s = result.summary()
    t = s["timings"]
    rows = [("scene", s["scene"]), ("method", s["method"]), ("DOFs", f"{s['dofs']:,}"),
            ("elements", f"{s['elements']} ({s['distinct_meshes']} distinct meshes, "
                         f"{s['factorizations']} factorizations, {s['factorization_backend']})"),
            ("umax", f"{s['umax']:.6e} m")]
    rows += result.history.report()
    if result.contact is not None:
        q = s["contact"]
        rows += [("twin pairs", ", ".join(f"{v} {k}" for k, v in s["steps"][-1]["counts"].items()
                                          if v)),
                 ("contact laws", f"compenetration {q['max_compenetration']:.2e} m, Coulomb "
                                  f"excess {q['max_coulomb_excess']:.2e} N")]
    if "cracks" in s:
        c = s["cracks"]
        p = c["peak"]
        peak = (f"peak {p['reaction']:.4g} N at {p['displacement']:.4g} m"
                if p["reaction"] is not None else f"peak at load factor {p['factor']:.4g}")
        rows.append(("cracks", f"{c['count']} ({c['increments']} increments, {c['rule']} "
                               f"rule), {peak} (step {p['step']})"))
    if s.get("reference", {}).get("relative_error") is not None:
        rows.append(("vs monolithic", f"{s['reference']['relative_error']:.2e} (relative, "
                                      "same mesh)"))
    rows.append(("time", ", ".join(f"{k} {v:.2f} s" for k, v in t.items())))
    rows.append(("written", str(out)))
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{w}}  {v}" for k, v in rows)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if args.command == "identify":
        return identify_command(args.test, Path(args.out), args.name)
    comm = parallel.world()
    root = comm.rank == 0
    if not root:  # the other MPI ranks work silently; rank 0 reports and writes
        args.quiet = True
    level = logging.WARNING if getattr(args, "quiet", False) else (
        logging.DEBUG if getattr(args, "verbose", False) else logging.INFO)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s",
                        stream=sys.stderr)
    try:
        if args.command == "check":
            scene = load_scene(args.scene)
            print(f"{args.scene}: valid ({scene.grid.rows} x {scene.grid.cols} elements, "
                  f"{len(scene.materials)} materials, {len(scene.loads)} loads)")
            return 0
        by_dir = args.command == "run" and bool(args.resume)  # decm run --resume DIR
        if args.command == "run" and not by_dir and (args.scene is None or args.out is None):
            if root:
                print("decm: error: decm run needs SCENE and --out DIR (or --resume DIR)",
                      file=sys.stderr)
            return EXIT_SCENE
        if by_dir:
            args.out = args.resume
        resume = args.resume is not None
        problem = output_problem(Path(args.out))
        if problem:  # before any work: a solve that cannot be written is not started
            if root:
                print(f"decm: error: --out {args.out}: {problem}", file=sys.stderr)
            return EXIT_SCENE
        if by_dir:
            scene = Checkpoint.saved_scene(args.out)
        else:
            path = shipped_scene(DEMO_SCENE) if args.command == "demo" else args.scene
            scene = load_scene(path)
        # the overrides are validated here, before any work starts
        scene = scene.with_solver(method=args.method, tol=args.tol, max_cycles=args.max_cycles,
                                  secant=args.secant,
                                  check=True if args.check else False if args.no_check else None)
        out = Path(args.out)
        if scene.dynamics is not None:
            return _dynamic_run(scene, out, args, root, comm)
        bar = _Progress(not args.quiet, scene.solver.max_cycles, scene.solver.tol)
        t0 = time.perf_counter()
        existed = out.exists()
        checkpoint = Checkpoint(out, scene) if scene.steps.count > 1 or \
            scene.relaxed_sides() or resume else None
        try:
            result = solve(scene, progress=bar, comm=comm, checkpoint=checkpoint,
                           resume=resume)
        except DecmError as err:
            if isinstance(err, SceneError):
                raise
            # a failure that a resumed run would meet again: its checkpoint is no use
            # (and a folder made only for it goes too); only a killed run leaves one
            if root and checkpoint is not None:
                checkpoint.clear()
                if not existed and out.is_dir() and not any(out.iterdir()):
                    out.rmdir()
            raise
        finally:
            bar.close()
        if scene.solver.check is None and result.dofs <= CHECK_DOFS and comm.size == 1:
            compare_with_monolithic(result)  # small enough to show the reference too
        if root:  # one result, written once
            result.write(out, figures=False if args.no_figures else None)
            if checkpoint is not None:
                checkpoint.clear()  # the run is whole: nothing to resume
        comm.barrier()
        if not args.quiet:
            print(f"decm {args.command}: done in {time.perf_counter() - t0:.2f} s")
            print(_table(result, out))
        return 0
    except SceneError as e:
        if root:
            print(f"decm: error in scene: {e}", file=sys.stderr)
        return EXIT_SCENE
    except DecmError as e:  # every other failure: with the history it carries, if any
        return _failed(root, e, [] if e.history is None else e.history.failure_report())


def _dynamic_run(scene, out: Path, args, root: bool, comm) -> int:
    """``decm run`` of a scene with ``[dynamics]``: one process runs it (the explicit steps
    use its threads), and the files are written only when the run is whole."""
    if comm.size > 1:
        raise SceneError("dynamics", "[dynamics]", "an explicit run uses one process and "
                         "its threads: start it without mpiexec")
    if args.resume is not None:
        raise SceneError("--resume", args.resume or str(out), "an explicit run keeps no "
                         "checkpoint: run it again")
    t0 = time.perf_counter()
    bar = _StepBar(not args.quiet)
    try:
        result = solve(scene, progress=bar)
    finally:
        bar.close()
    result.write(out, figures=False if args.no_figures else None)
    if not args.quiet:
        print(f"decm {args.command}: done in {time.perf_counter() - t0:.2f} s")
        print(_dynamic_table(result, out))
    return 0


def identify_command(test: str, out: Path, name: str | None) -> int:
    """``decm identify``: print the identification, write its TOML only when the law is whole."""
    if name is None:
        name = "".join(c if c.isascii() and (c.isalnum() or c in "_-") else "_"
                       for c in Path(test).stem) or "material"
    try:
        ident = identify(test)
        flaws = ident.flaws
        peak, at = ident.peak_average
        top, top_at = ident.peak_effective
        rows = [("test", f"{test} ({int(ident.row[-1])} rows)"), ("rule", RULE),
                ("E", f"{ident.E:.6g} Pa (first segment)"),
                ("average peak", f"{peak / 1e6:.4g} MPa at strain {at:.4g}"),
                ("D", f"{ident.damage.min():.4g} to {ident.damage.max():.4g}"),
                ("sigma_eff", f"{ident.sigma_eff[1] / 1e6:.4g} to {top / 1e6:.4g} MPa (at "
                              f"strain {top_at:.4g})"),
                ("monotone", "yes" if not flaws else
                 f"no, at {len(flaws)} row{'s' if len(flaws) > 1 else ''}: " + ", ".join(
                     f"row {f.row} ({f.problem})" for f in flaws[:5])
                 + (", ..." if len(flaws) > 5 else ""))]
        w = max(len(k) for k, _ in rows)
        print("\n".join(f"  {k:<{w}}  {v}" for k, v in rows))
        text = ident.to_toml(name)  # raises on a law that is not monotone
    except SceneError as e:
        print(f"decm: error: {e}", file=sys.stderr)
        print("  nothing was written", file=sys.stderr)
        return EXIT_SCENE
    try:
        write_atomic(out, text)
    except OSError as e:
        print(f"decm: error: --out {out}: {e.strerror or e}", file=sys.stderr)
        print("  nothing was written", file=sys.stderr)
        return EXIT_SCENE
    print(f"  {'written':<{w}}  {out} ([materials.{name}]: E and law; nu is yours to add)")
    return 0


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all: a temporary file beside it, renamed."""
    if path.is_dir():
        raise IsADirectoryError(21, "is a folder", str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.fchmod(fd, 0o666 & ~umask)  # as an ordinary new file (mkstemp makes it 0600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def output_problem(out: Path) -> str | None:
    """Why the output folder ``out`` cannot be written, or None: it is a file (or a device),
    a path under a file, or under a folder that cannot be written."""
    if out.exists() and not out.is_dir():
        return "exists and is not a folder"
    parent = out
    while not parent.exists():
        if parent.parent == parent:
            break
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        return f"lies under {parent}, which is a file, not a folder"
    if parent.exists() and not os.access(parent, os.W_OK | os.X_OK):
        return f"cannot be written ({parent} is not writable)"
    return None


def _failed(root: bool, error: Exception, lines: list) -> int:
    """Report a run that could not be solved (rank 0 only); nothing was written."""
    if root:
        print(f"decm: {type(error).__name__}: {error}", file=sys.stderr)
        for line in lines:
            print(line, file=sys.stderr)
        print("  nothing was written", file=sys.stderr)
    return EXIT_CONVERGENCE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
