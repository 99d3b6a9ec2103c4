"""The twin pairs of an explicit dynamic run: ties and contact by impulses.

After each step's velocity update (:mod:`decm_fast.analysis.dynamics`), the copies of the
pairs are corrected by impulses, equal and opposite on the two copies of a pair, so the
total momentum is kept:

- **ties** (a cohesive pair not yet debonded): its copies move as one. Copies tied
  together (through one pair or several, at a cross point) form a group, which takes the
  momentum-weighted mean of its copies' velocities: exactly what a merged node gets from
  the summed forces over the summed masses. A bonded-twin run is the merged-node run, to
  round-off;
- **contact** (predict, detect, correct): the velocities predicted would leave the pair's
  normal gap ``g + tau sign (v_b - v_a)`` at the end of the step; where that is an
  overlap, a normal impulse closes it exactly (a perfectly plastic impact of the two
  copies), and a tangential impulse stops the pair's slip, capped by Coulomb at mu times
  the normal impulse. Pairs share copies at the cross points, so the impulses are found
  pair after pair, in passes, until none changes (``kernels.contact_passes``);
- **debonding**: a tie's force is its copy's momentum change over the step; where it
  passes the pair's strength (tension cut-off, shear or Mohr-Coulomb, as in statics:
  :func:`~.laws.strength_ratios`) the pair debonds for good, and from the next step on it
  is a contact pair.

The copies' forces ``m dv / tau`` of the corrections are the contact forces of the energy
balance: their work over the step is the contact's (negative: the plastic impacts
dissipate).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .. import kernels
from .laws import strength_ratios

log = logging.getLogger(__name__)

MAX_PASSES = 200  # contact passes of one step
PASS_TOL = 1e-13  # an impulse change, of the largest momentum of a copy group, that ends them


@dataclass
class ExplicitPairs:
    """The twin pairs of an explicit run: the pairs, the time each cohesive pair debonded
    (NaN: it never did, or it is a contact pair), the worst overlap any step left (m,
    positive where the copies overlap), the most passes a step took, and at the end each
    pair's tie (True) and its last normal and tangential impulses (N s, on b)."""

    pairs: object
    debonded_at: np.ndarray
    worst_overlap: float
    max_passes: int
    tied: np.ndarray
    impulse_n: np.ndarray
    impulse_t: np.ndarray


class PairImpulses:
    """Ties and contact of the twin pairs by impulses (module docstring)."""

    def __init__(self, pairs, masses: np.ndarray, held: np.ndarray, scene):
        self.pairs = pairs
        self.an, self.at, self.bn, self.bt = (np.asarray(x, dtype=np.int64)
                                              for x in pairs.dofs())
        self.sign = np.asarray(pairs.sign, dtype=float)
        self.mu = np.asarray(pairs.friction, dtype=float)
        self.thickness = float(scene.analysis.thickness)
        self.masses = masses
        self.held = held
        self.tied = np.asarray(pairs.cohesive, dtype=bool).copy()
        self.debonded_at = np.full(len(pairs), np.nan)
        self.dofs = np.unique(np.concatenate([self.an, self.at, self.bn, self.bt]))
        self.pos = {name: np.searchsorted(self.dofs, x) for name, x in
                    (("an", self.an), ("at", self.at), ("bn", self.bn), ("bt", self.bt))}
        self.worst_overlap = 0.0
        self.max_passes = 0
        self.P_n = np.zeros(len(pairs))
        self.P_t = np.zeros(len(pairs))
        self._group()

    def _group(self) -> None:
        """The groups of copies that move as one: the tied pairs join their DOFs."""
        n = len(self.dofs)
        p = self.pos
        tied = np.flatnonzero(self.tied)
        i = np.concatenate([p["an"][tied], p["at"][tied]])
        j = np.concatenate([p["bn"][tied], p["bt"][tied]])
        graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
        self.n_groups, self.label = connected_components(graph, directed=False)
        d = self.dofs
        free = ~self.held[d]
        self.free = free
        self.group_mass = np.bincount(self.label, weights=np.where(free, self.masses[d], 0.0),
                                      minlength=self.n_groups)
        self.group_held = np.bincount(self.label, weights=(~free).astype(float),
                                      minlength=self.n_groups) > 0
        self.inv_m = np.where(self.group_held | (self.group_mass == 0.0), 0.0,
                              1.0 / np.where(self.group_mass > 0, self.group_mass, 1.0))
        self.g = {name: np.ascontiguousarray(self.label[x], dtype=np.int64)
                  for name, x in p.items()}

    def correct(self, u: np.ndarray, v: np.ndarray, tau: float, t: float,
                f_contact: np.ndarray) -> None:
        """Correct the velocities ``v`` (the next dual instant's, in place) of the pairs'
        copies; ``f_contact`` gets the copies' corrections as forces (``m dv / tau``)."""
        d = self.dofs
        before = v[d].copy()
        m = self.masses[d]
        mom = np.bincount(self.label, weights=np.where(self.free, m * before, 0.0),
                          minlength=self.n_groups)
        with np.errstate(invalid="ignore", divide="ignore"):
            gv = np.where(self.group_mass > 0, mom / self.group_mass, 0.0)
        if self.group_held.any():  # a held copy moves as its support says: so does its group
            count = np.bincount(self.label, weights=(~self.free).astype(float),
                                minlength=self.n_groups)
            vh = np.bincount(self.label, weights=np.where(self.free, 0.0, before),
                             minlength=self.n_groups)
            gv = np.where(self.group_held, vh / np.maximum(count, 1.0), gv)
        live = (~self.tied).astype(float)
        g = self.g
        gap = self.sign * (u[self.bn] - u[self.an])
        self.P_n[:] = 0.0
        self.P_t[:] = 0.0
        if live.any():
            tol = PASS_TOL * max(float(np.abs(mom).max(initial=0.0)), 1e-300)
            passes = kernels.contact_passes(g["an"], g["bn"], g["at"], g["bt"], self.sign,
                                            self.mu, gap, self.inv_m, gv, self.P_n, self.P_t,
                                            live, float(tau), tol, MAX_PASSES)
            self.max_passes = max(self.max_passes, int(passes))
            left = gap + tau * self.sign * (gv[g["bn"]] - gv[g["an"]])
            worst = float(np.max(np.where(live > 0, -left, 0.0), initial=0.0))
            self.worst_overlap = max(self.worst_overlap, worst)
        after = np.where(self.free, gv[self.label], before)
        v[d] = after
        f_contact[:] = 0.0
        f_contact[d] = np.where(self.free, m * (after - before) / tau, 0.0)
        if self.tied.any():
            self._debond(f_contact, t + tau)

    def _debond(self, f_contact: np.ndarray, t: float) -> None:
        """Debond the tied cohesive pairs whose tie force passed their strength."""
        free_b = ~self.held[self.bn]
        # the force on b (from a): its own correction, or minus a's where b is held
        F_n = np.where(free_b, f_contact[self.bn], -f_contact[self.an])
        F_t = np.where(~self.held[self.bt], f_contact[self.bt], -f_contact[self.at])
        lam_n = self.sign * F_n  # positive in compression: b pushed away from a
        ratio = strength_ratios(lam_n, F_t, self.pairs, self.thickness)
        broken = self.tied & (ratio > 1.0)
        if broken.any():
            self.tied &= ~broken
            self.debonded_at[broken] = t
            log.info("t = %.6g s: %d pairs debond (%d tied left)", t, int(broken.sum()),
                     int(self.tied.sum()))
            self._group()

    def record(self) -> ExplicitPairs:
        return ExplicitPairs(self.pairs, self.debonded_at.copy(), self.worst_overlap,
                             self.max_passes, self.tied.copy(), self.P_n.copy(),
                             self.P_t.copy())
