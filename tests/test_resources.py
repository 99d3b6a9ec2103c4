"""Runs the machine cannot hold are refused before any work (decm_fast.analysis.resources)."""

import dataclasses
import time

import pytest

import decm_fast as d
from decm_fast.analysis import resources
from decm_fast.scene import workloads
from decm_fast.scene.checks import MAX_NODES, node_estimate


def just_under_the_node_limit(method):
    scene = dataclasses.replace(workloads.periodic(8), inclusions=())
    size = scene.mesh.size

    def sized(h):
        return dataclasses.replace(scene, mesh=dataclasses.replace(scene.mesh, size=h,
                                                                   inclusion_size=h))

    while sum(node_estimate(sized(size))) < 0.9 * MAX_NODES:
        size *= 0.95
    return sized(size).with_solver(method=method)


def test_a_mesh_just_under_the_node_limit_is_refused_monolithic_before_meshing():
    scene = just_under_the_node_limit("monolithic")
    need, dofs = resources.memory_estimate(scene)
    assert dofs > 3e7 and need > 4e10  # tens of GB: it ended in MemoryError after meshing
    t = time.perf_counter()
    with pytest.raises(d.SceneError, match=r"mesh\.size.*GB.*decm-fast") as err:
        d.solve(scene)
    assert time.perf_counter() - t < 1.0  # refused up front
    assert "available" in str(err.value)


def test_the_estimate_follows_the_type_sharing():
    shared, _ = resources.memory_estimate(workloads.periodic(64).with_solver(method="decm-fast"))
    distinct, _ = resources.memory_estimate(workloads.random(64).with_solver(method="decm-fast"))
    mono, _ = resources.memory_estimate(workloads.random(64).with_solver(method="monolithic"))
    assert shared < 0.4e9 < distinct < mono  # measured: 0.32, 1.3 and 2.9 GB above baseline
    assert resources.distinct_fraction(workloads.periodic(64)) < 0.01
    assert resources.distinct_fraction(workloads.random(8)) == 1.0


def test_a_run_that_fits_is_not_refused_and_one_that_does_not_is(monkeypatch):
    scene = workloads.periodic(4)
    resources.check_memory(scene)  # no error on this machine
    monkeypatch.setattr(resources, "available_memory", lambda: 1e5)
    with pytest.raises(d.SceneError, match=r"mesh\.size"):
        d.solve(scene, method="decm-fast")
