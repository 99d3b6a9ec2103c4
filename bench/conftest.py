"""Benchmark harness: per-run peak memory, references, and the report written at the end.

Run with ``bash bench/run.sh`` (see docs/validation/benchmarks.md). Every measurement of one
session lands in ``bench/results/``: ``benchmark.json`` (pytest-benchmark), ``results.json``
(all figures), ``table.md`` and ``error_vs_time.png``.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).parent
RESULTS = HERE / "results"
sys.path.insert(0, str(HERE))

RECORDS: list = []
REFERENCES: dict = {}  # (workload, n) -> monolithic displacement


def reset_peak() -> None:
    """Reset the process's peak resident set (Linux: clear_refs 5 resets VmHWM)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:  # pragma: no cover - not Linux
        pass


def peak_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")  # pragma: no cover


def current_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")  # pragma: no cover


@pytest.fixture(scope="session")
def records():
    return RECORDS


@pytest.fixture(scope="session")
def references():
    return REFERENCES


def max_size() -> int:
    """Largest grid side measured (``DECM_BENCH_MAX``; default 64)."""
    return int(os.environ.get("DECM_BENCH_MAX", "64"))


def pytest_sessionfinish(session, exitstatus):
    if not RECORDS:
        return
    from report import write_report

    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "results.json").write_text(json.dumps(RECORDS, indent=1, default=_plain) + "\n")
    write_report(RECORDS, RESULTS)


def _plain(x):
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(type(x).__name__)
