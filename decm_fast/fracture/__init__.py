"""Crack nucleation and direction in the Mohr plane, against Leon's domain (tension positive).

- :mod:`.leon`: Leon's parabola ``tau^2 = a (f_t - sigma)``, the signed distance of Mohr
  circles from it, the candidate crack planes, and the nucleation scan over the triangles.
"""

from .leon import NEVER_CRACKS, LeonDomain, MohrPlanes, leon_a, scan

__all__ = ["NEVER_CRACKS", "LeonDomain", "MohrPlanes", "leon_a", "scan"]
