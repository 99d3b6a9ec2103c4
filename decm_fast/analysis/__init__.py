"""Analyses that drive the solvers over a run: the static load steps (cracking, secant
iterations and explicit dynamics will join them)."""

from .records import ContactRun, LoadStep, Run
from .static import StaticAnalysis, solve

__all__ = ["ContactRun", "LoadStep", "Run", "StaticAnalysis", "solve"]
