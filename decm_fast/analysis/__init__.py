"""Analyses that drive the solvers over a run: the static load steps, and the loop of Fig. 32
that grows cracks in them (secant iterations and explicit dynamics will join them)."""

from .cracking import CrackingAnalysis, CrackRun, tip_checks
from .records import ContactRun, LoadStep, Run
from .static import StaticAnalysis, compare_with_monolithic, solve

__all__ = ["ContactRun", "CrackRun", "CrackingAnalysis", "LoadStep", "Run", "StaticAnalysis",
           "compare_with_monolithic", "solve", "tip_checks"]
