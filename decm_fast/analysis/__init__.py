"""Analyses that drive the solvers over a run: the static load steps, the loop of Fig. 32
that grows cracks in them, and explicit dynamics on the time complex (Section 4)."""

from .cracking import CrackingAnalysis, CrackRun, tip_checks
from .dynamics import DynamicHistory, DynamicRun, simulate
from .records import ContactRun, LoadStep, Run
from .static import StaticAnalysis, compare_with_monolithic, solve

__all__ = ["ContactRun", "CrackRun", "CrackingAnalysis", "DynamicHistory", "DynamicRun",
           "LoadStep", "Run", "StaticAnalysis", "compare_with_monolithic", "simulate", "solve",
           "tip_checks"]
