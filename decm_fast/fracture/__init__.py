"""Crack nucleation and direction in the Mohr plane, against Leon's domain (tension positive).

- :mod:`.leon`: Leon's parabola ``tau^2 = a (f_t - sigma)``, the signed distance of Mohr
  circles from it, the candidate crack planes, and the nucleation scan over the triangles.
- :mod:`.tips`: the criterion at a tip (the polygon's Mohr circles, the pole and hoop rules,
  branching).
- :mod:`.cracks`: the cracks of a run, their branches, and how a tip grows.
- :mod:`.contours`: bonded inclusion contours, judged by the traction on them, along which
  a crack may detach an inclusion.
- :mod:`.interfaces`: a tip reaching a contact or cohesive interface runs along it or
  crosses it, whichever of the interface's and the material's criteria is the more critical.
- :mod:`.setup`: what a cracking run reads from its scene once (strengths, r, increment,
  rule, contours).
- :mod:`.criterion`: the criterion at every tip of a run's cracks on the merged mesh, and
  the onset between two load states.
- :mod:`.growth`: one increment of a tip (in its direction, along a contour, or both ways).
- :mod:`.nucleation`: the nucleation scan and its choice, and the crack started there.
"""

from .leon import NEVER_CRACKS, LeonDomain, MohrPlanes, leon_a, scan

__all__ = ["NEVER_CRACKS", "LeonDomain", "MohrPlanes", "leon_a", "scan"]
