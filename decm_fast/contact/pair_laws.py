"""The law of every twin pair, as per-pair arrays: what the softening settle
(:mod:`.joints`) takes besides the pair problem.

A caller builds one :class:`PairLaws` for the pairs of its :class:`~decm_fast.mesh.Pairs`
(same order, same length) and hands it to :func:`~.joints.settle_joints` with the
:class:`~.problem.PairProblem` of those pairs:

- the scene's interfaces: :meth:`PairLaws.from_scene` where some interface softens, or
  :meth:`PairLaws.of_interfaces` (a cohesive interface with ``G_F`` a Lourenco-Rots
  joint, a contact interface's pairs contact, a brittle one's tied until its strength);
- crack faces (the crack analysis): :meth:`PairLaws.faces` gives every pair the cohesive
  face law of one :class:`~.softening.Softening` curve (Camacho-Ortiz with weight ``beta``,
  secant unloading, contact with ``friction`` when closed); :meth:`PairLaws.join` puts
  several sets of pairs (faces after the interfaces' pairs) in one record, in the order of
  the concatenated pairs.

Every strength is a traction (Pa), every energy per area (N/m), the stiffnesses per area
(N/m^3; ``inf``: rigid, the pair is tied until it yields), and ``area`` the pair's tributary
area (length times thickness, m^2), so a pair's force is its traction times its area.

The history variables (``kappa_1``, ``kappa_2``, ``wp_n``, ``wp_t``, ``delta_max``,
``yielded``) are those of the last converged step; the settle reads them and writes the
step's values back once the step has converged (:meth:`PairLaws.commit`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from ..scene import Interface
from .softening import CURVES, Softening

CONTACT, FACE, JOINT = 0, 1, 2
KIND_NAMES = ("contact", "face", "joint")

__all__ = ["CONTACT", "FACE", "JOINT", "KIND_NAMES", "PairLaws"]

HISTORY = ("kappa_1", "kappa_2", "wp_n", "wp_t", "delta_max", "yielded")


@dataclass
class PairLaws:
    """Per pair (module docstring):

    - ``kind``: :data:`CONTACT` (unilateral contact with Coulomb ``friction``, a penalty
      normal in compression and a penalty stick bounded by ``friction`` times it, as the
      face law has them once a face is closed; a ``brittle`` one is a brittle cohesive
      interface's pair, tied until its strength, :func:`~.laws.force_ratios`),
      :data:`FACE` (a cohesive crack face: the ``curve`` in the effective opening of
      weight ``beta``, its sliding of mode II energy ``G_F_II``, secant unloading; contact
      when closed; with a finite ``leon_a`` it yields on Leon's parabola and takes, as it
      yields, the ``beta`` that puts its law's strength at its traction) or
      :data:`JOINT` (Lourenco & Rots' interface: tension cut-off ``f_t`` softening along
      the ``curve`` with ``G_F``, Coulomb ``cohesion`` softening exponentially with
      ``G_F_II``, its friction coefficient from ``friction`` to ``residual_friction`` as the
      cohesion softens, the two coupled; ``kn``, ``ks`` its elastic stiffness);
    - ``curve``: the code of a :data:`~.softening.CURVES` entry;
    - ``brittle``: a :data:`CONTACT` pair tied until its strength (``f_t``, ``cohesion``;
      ``mohr_coulomb``: that shear strength grows by ``friction`` times the compression),
      contact for good once past it;
    - the history: ``kappa_1`` and ``kappa_2`` the softening parameters of the tension and
      the shear surface (m), ``wp_n`` and ``wp_t`` the plastic opening and slip (m),
      ``delta_max`` a face's largest effective opening (m), ``yielded`` whether a rigid pair
      has left its tie.
    """

    kind: np.ndarray
    f_t: np.ndarray
    G_F: np.ndarray
    cohesion: np.ndarray
    G_F_II: np.ndarray
    curve: np.ndarray
    beta: np.ndarray
    leon_a: np.ndarray
    friction: np.ndarray
    residual_friction: np.ndarray
    kn: np.ndarray
    ks: np.ndarray
    area: np.ndarray
    brittle: np.ndarray
    mohr_coulomb: np.ndarray
    kappa_1: np.ndarray
    kappa_2: np.ndarray
    wp_n: np.ndarray
    wp_t: np.ndarray
    delta_max: np.ndarray
    yielded: np.ndarray

    def __len__(self):
        return len(self.kind)

    @classmethod
    def uniform(cls, n: int, kind: int, area, *, f_t=np.inf, G_F=np.inf, cohesion=np.inf,
                G_F_II=np.inf, curve: str = "exponential", beta=1.0, leon_a=np.inf,
                friction=0.0,
                residual_friction=None, kn=np.inf, ks=np.inf) -> PairLaws:
        """``n`` pairs of one law; ``area`` per pair (or one value); the history at rest."""
        def full(v, dtype=float):
            return np.broadcast_to(np.asarray(v, dtype=dtype), (n,)).copy()
        rf = friction if residual_friction is None else residual_friction
        zero = np.zeros(n)
        return cls(kind=full(kind, np.int64), f_t=full(f_t), G_F=full(G_F),
                   cohesion=full(cohesion), G_F_II=full(G_F_II),
                   curve=full(CURVES[curve], np.int64), beta=full(beta),
                   leon_a=full(leon_a),
                   friction=full(friction), residual_friction=full(rf), kn=full(kn),
                   ks=full(ks), area=full(area), brittle=np.zeros(n, dtype=bool),
                   mohr_coulomb=np.zeros(n, dtype=bool), kappa_1=zero.copy(),
                   kappa_2=zero.copy(),
                   wp_n=zero.copy(), wp_t=zero.copy(), delta_max=zero.copy(),
                   yielded=np.zeros(n, dtype=bool))

    @classmethod
    def faces(cls, softening: Softening, area, beta: float = 1.0,
              G_F_II: float | None = None, leon_a: float | None = None,
              friction: float = 0.0) -> PairLaws:
        """Cohesive crack faces, one per entry of ``area``: the curve of ``softening`` in
        Camacho & Ortiz's effective opening (weight ``beta``), rigid until ``f_t``; their
        mode II energy ``G_F_II`` (None: the curve's G_F; :mod:`.softening`); ``leon_a``:
        they yield on Leon's parabola of that ``a`` (None: on their effective traction,
        :mod:`.face_law`)."""
        area = np.atleast_1d(np.asarray(area, dtype=float))
        return cls.uniform(len(area), FACE, area, f_t=softening.f_t, G_F=softening.G_F,
                           G_F_II=softening.G_F if G_F_II is None else G_F_II,
                           curve=softening.curve, beta=beta,
                           leon_a=np.inf if leon_a is None else leon_a, friction=friction)

    @classmethod
    def join(cls, *parts: PairLaws) -> PairLaws:
        """The pairs of ``parts`` in one record, in order."""
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                      for f in fields(cls)})

    @classmethod
    def from_scene(cls, scene, pairs, thickness: float, mesh) -> PairLaws | None:
        """The laws of the scene's pairs (``pairs`` of :func:`~decm_fast.mesh.split_twins`),
        or None where no interface softens (the contact settles then run as they always
        did): :meth:`of_interfaces`."""
        relaxed = scene.relaxed_sides()
        if not any(sp.softens for sp in relaxed.values()):
            return None  # every scene without softening joints: nothing read per pair
        if not any(sp is not None and sp.softens
                   for sp in (relaxed.get(tuple(side)) for side in pairs.sides)):
            return None
        return cls.of_interfaces(scene, pairs, thickness)

    @classmethod
    def of_interfaces(cls, scene, pairs, thickness: float) -> PairLaws:
        """The laws of the interfaces' pairs ``pairs``: a softening interface's pairs are
        joints, every other pair keeps its contact or brittle cohesive law
        (:data:`CONTACT`); a pair on no interface's side (a crack face's) is contact, its
        caller giving it its own law."""
        relaxed = scene.relaxed_sides()
        specs = [relaxed.get(tuple(side)) for side in pairs.sides]
        specs = [Interface(kind="contact", between="all") if sp is None else sp
                 for sp in specs]
        n = len(specs)

        def column(get, default=np.inf):
            return np.array([default if get(sp) is None else get(sp) for sp in specs],
                            dtype=float)

        joint = np.array([sp.softens for sp in specs], dtype=bool)
        stiff = [sp.stiffness or (np.inf, np.inf) for sp in specs]
        laws = cls.uniform(n, CONTACT, np.asarray(pairs.length, dtype=float) * thickness)
        laws.kind = np.where(joint, JOINT, CONTACT).astype(np.int64)
        laws.f_t = column(lambda sp: sp.tensile_strength)
        laws.G_F = column(lambda sp: sp.G_F)
        # a joint's cohesion; a brittle pair's shear strength (its Mohr-Coulomb cohesion)
        laws.cohesion = np.where(joint, column(lambda sp: sp.cohesion),
                                 np.asarray(pairs.shear, dtype=float))
        laws.G_F_II = column(lambda sp: sp.G_F_II)
        laws.curve = np.array([CURVES[sp.softening or "exponential"] for sp in specs],
                              dtype=np.int64)
        laws.friction = np.asarray(pairs.friction, dtype=float).copy()
        laws.residual_friction = np.where(
            np.isnan(column(lambda sp: sp.residual_friction, np.nan)), laws.friction,
            column(lambda sp: sp.residual_friction, np.nan))
        laws.kn = np.array([k[0] for k in stiff], dtype=float)
        laws.ks = np.array([k[1] for k in stiff], dtype=float)
        laws.brittle = np.asarray(pairs.cohesive, dtype=bool) & ~joint
        laws.mohr_coulomb = np.asarray(pairs.mohr_coulomb, dtype=bool) & laws.brittle
        return laws

    def select(self, keep: np.ndarray) -> PairLaws:
        """The pairs selected by the bool mask (or indices) ``keep``."""
        return PairLaws(**{f.name: getattr(self, f.name)[keep] for f in fields(self)})

    @property
    def softening(self) -> np.ndarray:
        """The pairs whose law softens (faces and joints)."""
        return self.kind != CONTACT

    @property
    def rigid(self) -> np.ndarray:
        """The pairs tied until they yield: softening ones without an elastic stiffness,
        and brittle ones."""
        return (self.softening & ~np.isfinite(self.kn)) | self.brittle

    def history(self) -> dict:
        """A copy of the history variables (the step's start)."""
        return {k: getattr(self, k).copy() for k in HISTORY}

    def commit(self, values: dict) -> None:
        """Write the converged step's history ``values`` (the keys of :meth:`history`)."""
        for k in HISTORY:
            setattr(self, k, np.asarray(values[k]).copy())

    def at_rest(self) -> PairLaws:
        """The same laws with the history of an untouched structure."""
        n = len(self)
        return replace(self, kappa_1=np.zeros(n), kappa_2=np.zeros(n), wp_n=np.zeros(n),
                       wp_t=np.zeros(n), delta_max=np.zeros(n),
                       yielded=np.zeros(n, dtype=bool))
