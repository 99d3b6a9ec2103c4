"""decm-fast on two MPI ranks gives the one-process result, and one result is written."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest

import decm_fast as d
from decm_fast.mesh import block_partition, build_mesh
from decm_fast.scene import workloads
from decm_fast.solvers import parallel

ROOT = Path(__file__).parent.parent
MPIEXEC = shutil.which("mpiexec", path=str(Path(sys.executable).parent)) or shutil.which("mpiexec")


def _mpiexec(args, timeout=180):
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    return subprocess.run([MPIEXEC, "-n", "2", sys.executable, *args], capture_output=True,
                          text=True, timeout=timeout, env=env, cwd=ROOT)


@pytest.mark.skipif(MPIEXEC is None, reason="mpiexec not installed (extra [mpi])")
def test_cli_on_two_ranks_equals_one_process(tmp_path):
    scene = ROOT / "scenes" / "paper_3x3_inclusions.toml"
    out = tmp_path / "mpi"
    p = _mpiexec(["-m", "decm_fast.cli", "run", str(scene), "--out", str(out), "--method",
                  "decm-fast", "--no-figures"])
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.count("decm run: done") == 1  # one rank reports
    assert sorted(f.name for f in out.iterdir()) == ["result.vtu", "summary.json"]
    s = json.loads((out / "summary.json").read_text())
    assert s["ranks"] == 2 and s["method"] == "decm-fast"
    u_mpi = meshio.read(out / "result.vtu").point_data["displacement"][:, :2]
    ref = d.solve(d.load_scene(scene), method="decm-fast", check=False)
    assert np.abs(u_mpi - ref.displacement).max() <= 1e-10 * np.abs(ref.displacement).max()
    assert s["iterations"] == ref.iterations


@pytest.mark.skipif(MPIEXEC is None, reason="mpiexec not installed (extra [mpi])")
def test_library_on_two_ranks_non_periodic(tmp_path):
    script = tmp_path / "run.py"
    script.write_text(
        "import numpy as np, decm_fast as d\n"
        "from decm_fast.scene import workloads\n"
        "from decm_fast.solvers import parallel\n"
        "comm = parallel.world()\n"
        "sc = workloads.random(5, seed=2)\n"
        "r = d.solve(sc, method='decm-fast', check=False)\n"
        "if comm.rank == 0:\n"
        f"    np.save({str(tmp_path / 'u.npy')!r}, r.u)\n"
        "    print('ranks', comm.size, 'iterations', r.iterations)\n")
    p = _mpiexec([str(script)])
    assert p.returncode == 0, p.stderr[-2000:]
    assert "ranks 2" in p.stdout
    ref = d.solve(workloads.random(5, seed=2), method="decm-fast", check=False)
    u = np.load(tmp_path / "u.npy")
    assert np.abs(u - ref.u).max() <= 1e-10 * np.abs(ref.u).max()


@pytest.mark.skipif(MPIEXEC is None, reason="mpiexec not installed (extra [mpi])")
def test_each_rank_meshes_its_own_block(tmp_path):
    # every element distinct: each rank meshes its 3 x 6 block (and the sides it touches),
    # and both end with the whole mesh, the one that one process builds
    script = tmp_path / "run.py"
    script.write_text(
        "import numpy as np\n"
        "from decm_fast.analysis.static import mesh_share\n"
        "from decm_fast.mesh import build_mesh\n"
        "from decm_fast.scene import workloads\n"
        "from decm_fast.solvers import parallel\n"
        "comm = parallel.world()\n"
        "sc = workloads.random(6, seed=3)\n"
        "gm = build_mesh(sc, share=mesh_share(sc, comm))\n"
        "counts = comm.allgather(gm.meshed_here)\n"
        "same = comm.allgather(gm.points.tobytes() + gm.triangles.tobytes())\n"
        "if comm.rank == 0:\n"
        f"    np.savez({str(tmp_path / 'mesh.npz')!r}, points=gm.points, triangles=gm.triangles,"
        " counts=counts, same=same[0] == same[1])\n")
    p = _mpiexec([str(script)])
    assert p.returncode == 0, p.stderr[-2000:]
    out = np.load(tmp_path / "mesh.npz")
    assert list(out["counts"]) == [18, 18] and bool(out["same"])
    serial = build_mesh(workloads.random(6, seed=3))
    assert serial.meshed_here == 36
    assert np.array_equal(out["points"], serial.points)
    assert np.array_equal(out["triangles"], serial.triangles)


@pytest.mark.skipif(MPIEXEC is None, reason="mpiexec not installed (extra [mpi])")
def test_contact_on_two_ranks_sharing_the_cores(tmp_path):
    # no thread variables set: the ranks split the cores between them themselves
    script = tmp_path / "run.py"
    script.write_text(
        "import numpy as np, decm_fast as d\n"
        "from decm_fast import threads\n"
        "from decm_fast.solvers import parallel\n"
        "comm = parallel.world()\n"
        f"r = d.solve(d.load_scene({str(ROOT / 'scenes' / 'contact_friction_blocks.toml')!r}),"
        " method='decm-fast', check=False)\n"
        "if comm.rank == 0:\n"
        f"    np.save({str(tmp_path / 'u.npy')!r}, r.u)\n"
        "    print('ranks', r.ranks, 'threads', threads.shared())\n"
        "    print('states', ' '.join(r.pair_table()['state']))\n")
    env = {k: v for k, v in os.environ.items() if k not in parallel.THREAD_VARIABLES}
    p = subprocess.run([MPIEXEC, "-n", "2", sys.executable, str(script)], capture_output=True,
                       text=True, timeout=180, env=env, cwd=ROOT)
    assert p.returncode == 0, p.stderr[-2000:]
    cores = len(os.sched_getaffinity(0))
    assert f"ranks 2 threads {max(1, cores // 2)}" in p.stdout
    ref = d.solve(d.load_scene(ROOT / "scenes" / "contact_friction_blocks.toml"),
                  method="decm-fast", check=False)
    assert f"states {' '.join(ref.pair_table()['state'])}" in p.stdout
    u = np.load(tmp_path / "u.npy")
    assert np.abs(u - ref.u).max() <= 1e-10 * np.abs(ref.u).max()


def test_block_partition_is_balanced_and_contiguous():
    part = block_partition(7, 5, 4)
    counts = np.bincount(part)
    assert len(counts) == 4 and counts.min() >= 7 * 5 // 4 - 3
    grid = part.reshape(7, 5)
    # blocks: each rank's elements form one rectangle
    for q in range(4):
        r, c = np.nonzero(grid == q)
        assert (grid[r.min():r.max() + 1, c.min():c.max() + 1] == q).all()
    with pytest.raises(ValueError, match="at most one rank per element"):
        block_partition(2, 2, 5)


@pytest.mark.skipif(MPIEXEC is None, reason="mpiexec not installed (extra [mpi])")
def test_a_cracking_run_on_two_ranks(tmp_path):
    """The strip's notch grows on two ranks as on one: every rank meshes the same cracks and
    the twin-node problem is shared; one result is written."""
    script = tmp_path / "run.py"
    script.write_text(
        "import sys, json\n"
        f"sys.path.insert(0, {str(ROOT / 'tests')!r})\n"
        "from test_cracking import strip\n"
        "import decm_fast as d\n"
        "from decm_fast.solvers import parallel\n"
        "comm = parallel.world()\n"
        "r = d.solve(strip('hoop', 'decm-fast', nucleation=False))\n"
        "if comm.rank == 0:\n"
        "    p = r.run.cracks.cracks[0].branches[0].path()\n"
        "    json.dump({'ranks': r.ranks, 'path': p.tolist()}, "
        f"open({str(tmp_path / 'o.json')!r}, 'w'))\n")
    p = _mpiexec([str(script)])
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads((tmp_path / "o.json").read_text())
    from test_cracking import strip

    ref = d.solve(strip("hoop", "decm-fast", nucleation=False))
    path = np.array(out["path"])
    p_ref = ref.run.cracks.cracks[0].branches[0].path()
    assert out["ranks"] == 2 and len(path) == len(p_ref)
    # the same path within a tenth of r (the meshes follow the paths, so the solvers'
    # round-off moves the later vertices a little)
    assert np.abs(path - p_ref).max() < 0.1 * ref.run.cracks.radius
