"""Crack nucleation and direction in the Mohr plane, against Leon's domain (tension positive).

- :mod:`.leon`: Leon's parabola ``tau^2 = a (f_t - sigma)``, the signed distance of Mohr
  circles from it, the candidate crack planes, and the nucleation scan over the triangles.
- :mod:`.tips`: the criterion at a tip (the polygon's Mohr circles, the pole and hoop rules,
  branching).
- :mod:`.cracks`: the cracks of a run, their branches, and how a tip grows.
- :mod:`.contours`: bonded inclusion contours, judged by the traction on them, along which
  a crack may detach an inclusion.
"""

from .leon import NEVER_CRACKS, LeonDomain, MohrPlanes, leon_a, scan

__all__ = ["NEVER_CRACKS", "LeonDomain", "MohrPlanes", "leon_a", "scan"]
