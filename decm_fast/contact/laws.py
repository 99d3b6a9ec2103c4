"""The contact laws at the twin pairs (Section 2.1): states, the next change to make, and the
history of the changes.

A pair is ``bonded`` (cohesive, intact), ``stick`` (closed, tied in both directions),
``slip`` (closed in the normal direction, the tangential force at mu |N| opposing the slip)
or ``open`` (Mode I: no force). A cohesive pair that broke is ``debonded`` and behaves as a
contact pair from then on.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..solvers.history import History

BONDED, STICK, SLIP, OPEN = 0, 1, 2, 3
STATE_NAMES = ("bonded", "stick", "slip", "open")


class PairChange(NamedTuple):
    """One change of one pair: in load step ``step``, contact iteration ``iteration``, pair
    ``pair`` went from state ``old`` to ``new``; ``measure`` is the scaled violation (or the
    strength ratio, for a debonding) that called for it."""

    step: int
    iteration: int
    pair: int
    old: int
    new: int
    measure: float


@dataclass
class ContactHistory(History):
    """The contact iterations of a run: ``gaps`` holds, per iteration, the largest scaled
    violation of the contact laws (overlap, tension, Coulomb excess, slip reversal) and of
    the friction balance, so the last one of a converged step is within ``tol``;
    ``changes`` every state change of every pair; ``per_step`` the iterations of each load
    step; ``splitting_per_step`` the splitting iterations before a Newton settle's."""

    changes: list = field(default_factory=list)  # PairChange
    per_step: list = field(default_factory=list)
    # changes undone because they left a rigid-body motion free (PairChange each)
    refused: list = field(default_factory=list)
    # per load step, the splitting iterations that gave the Newton settle its first sets
    # (0: none ran)
    splitting_per_step: list = field(default_factory=list)

    measure = "largest scaled violation of the contact laws"

    def pair_history(self, pair: int) -> list:
        """Every change of one pair, in order."""
        return [c for c in self.changes if c.pair == pair]

    def as_dict(self) -> dict:
        d = super().as_dict()
        d.pop("gaps")  # one per contact iteration: the per-step counts and changes tell more
        return {**d, "iterations_per_step": self.per_step,
                "splitting_per_step": self.splitting_per_step,
                "changes": [{"step": c.step, "iteration": c.iteration, "pair": c.pair,
                             "from": STATE_NAMES[c.old], "to": STATE_NAMES[c.new],
                             "measure": c.measure} for c in self.changes[-200:]]}

    def report(self) -> list:
        return [("load steps", f"{len(self.per_step)}, contact iterations "
                               f"{self.iterations}")]

    def failure_report(self) -> list:
        return ["  last pair changes: " + "; ".join(
            f"step {c.step} pair {c.pair} {STATE_NAMES[c.old]}->{STATE_NAMES[c.new]}"
            for c in self.changes[-6:])] if self.changes else []


def next_change(state, debonded, gap, lam_n, lam_t, slip_t, slip_ref, pairs, thickness, uscale,
                fscale, tol, reversals=True, refused=None):
    """The one change to make now (pair, new state, measure), or None when all laws hold,
    and the largest scaled violation of the contact laws (0 when none is violated).

    Among the contact laws the largest violation goes first, whatever its kind, each measured
    against the scale of its quantity (gaps and slips against the largest displacement,
    forces against the largest force): a tiny overlap must not jump ahead of a pair far past
    its friction limit, or pairs at the edge of contact flip back and forth while the rest
    of the interface is still far from settled. Debonding, which cannot be undone, waits
    until the contact laws hold. ``reversals=False`` leaves slip reversals unjudged (the
    friction forces are still being balanced). ``refused`` (bool per pair): pairs whose
    change was undone since the last change made (it left a rigid-body motion free); their
    contact laws wait, and the largest such violation is returned as a third value (pair,
    measure), or None."""
    if not len(state):
        return None, 0.0, None
    contact = ~pairs.cohesive | debonded
    closed_contact = contact & ((state == STICK) | (state == SLIP))
    none = np.full(len(state), -np.inf)
    # compenetration of an open pair: align it (Mode II), the largest overlap first
    over = np.where((state == OPEN) & (gap < 0), -gap / uscale, none)
    # a closed contact pair in tension opens (Mode I: no force)
    tension = np.where(closed_contact & (lam_n < 0), -lam_n / fscale, none)
    # Coulomb: a sticking pair whose tangential force exceeds mu |n| slips
    excess = np.where(contact & (state == STICK),
                      (np.abs(lam_t) - pairs.friction * np.maximum(lam_n, 0.0)) / fscale, none)
    # a slipping pair whose slip runs along its friction force (lam_t on b) sticks again
    wrong = np.where((state == SLIP) & reversals,
                     (slip_t - slip_ref) * np.sign(lam_t) / uscale, none)
    laws = np.stack([over, tension, excess, wrong])
    waiting = None
    if refused is not None and refused.any():
        held_back = np.where(refused[None, :], laws, -np.inf).max(axis=0)
        q = int(np.argmax(held_back))
        if held_back[q] > tol:
            waiting = (q, float(held_back[q]))
        laws = np.where(refused[None, :], -np.inf, laws)
    kind, p = np.unravel_index(np.argmax(laws), laws.shape)
    worst = max(float(laws[kind, p]), 0.0, waiting[1] if waiting else 0.0)
    if laws[kind, p] > tol:
        return (int(p), (STICK, OPEN, SLIP, STICK)[kind], float(laws[kind, p])), worst, waiting
    if waiting is not None:  # nothing else may change: the held-back change must be made
        return None, worst, waiting
    debond = next_debonding(state, lam_n, lam_t, pairs, thickness)
    return (None if debond is None else (debond[0], STICK, debond[1])), worst, None


def next_debonding(state, lam_n, lam_t, pairs, thickness):
    """The cohesive pair most past its strength, which debonds for good (the nodal
    relaxation of Fig. 6): (pair, strength ratio), or None. A Mohr-Coulomb joint's shear
    strength is its cohesion plus friction times its compression."""
    ratio = strength_ratios(lam_n, lam_t, pairs, thickness)
    ratio = np.where((state == BONDED) & (ratio > 1.0 + 1e-12), ratio, -np.inf)
    if ratio.max(initial=-np.inf) > 0:
        p = int(np.argmax(ratio))
        return p, float(ratio[p])
    return None


def strength_ratios(lam_n, lam_t, pairs, thickness) -> np.ndarray:
    """Per pair, its forces over its cohesive strength (above 1: past it; NaN where the
    pair is not cohesive): :func:`force_ratios` with the pairs' strengths."""
    return force_ratios(lam_n, lam_t, pairs.length * thickness, pairs.tensile, pairs.shear,
                        pairs.mohr_coulomb, pairs.friction)


def force_ratios(lam_n, lam_t, area, tensile, shear, mohr_coulomb, friction) -> np.ndarray:
    """Per pair, the larger of its tension over its tensile strength and its shear over its
    shear strength, a Mohr-Coulomb joint's shear strength being its cohesion ``shear`` plus
    ``friction`` times its compression (``lam_n`` positive in compression; strengths in
    Pa over the pairs' ``area``)."""
    shear = area * shear + np.where(mohr_coulomb, friction * np.maximum(lam_n, 0.0), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.fmax(np.where(lam_n < 0, -lam_n, 0.0) / (area * tensile),
                       np.abs(lam_t) / shear)
