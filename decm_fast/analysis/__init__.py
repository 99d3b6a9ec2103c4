"""Analyses that drive the solvers over a run: the static load steps, the loop of Fig. 32
that grows cracks in them, and explicit dynamics on the time complex (Section 4).

- :mod:`.run`: :func:`solve`, which sends a scene to its analysis;
- :mod:`.static`: the static load steps, bonded or with contact (:func:`solve_static`);
- :mod:`.cracking`: the load steps that grow cracks (the loop of Fig. 32), on its working
  state (:mod:`.crack_state`), with its records (:mod:`.crack_records`), the pieces the
  cracks cut free (:mod:`.free_pieces`) and the secant iterations around the crack faces'
  contact (:mod:`.crack_secant`);
- :mod:`.dynamics`: the explicit dynamic run (:func:`simulate`), its records in
  :mod:`.dynamic_records`;
- :mod:`.records`, :mod:`.equilibrium`, :mod:`.checkpoint` and :mod:`.resources`: what a
  run returns, how its fields are verified, how it is resumed, and what memory it needs.
"""

from .cracking import CrackingAnalysis, CrackRun, tip_checks
from .dynamic_records import DynamicHistory, DynamicRun
from .dynamics import simulate
from .records import ContactRun, LoadStep, Run
from .run import solve
from .static import StaticAnalysis, compare_with_monolithic, solve_static

__all__ = ["ContactRun", "CrackRun", "CrackingAnalysis", "DynamicHistory", "DynamicRun",
           "LoadStep", "Run", "StaticAnalysis", "compare_with_monolithic", "simulate", "solve",
           "solve_static", "tip_checks"]
