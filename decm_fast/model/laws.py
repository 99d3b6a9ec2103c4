"""The effective laws of a model's materials (Section 2.3) as the secant kernel reads them,
and the equivalent strain they are read at.

The equivalent strain of a triangle is the magnitude of its compressive principal strain
(the smaller principal strain, mechanical: total minus imposed). In a uniaxial compression
test it is the strain along the load, so the law is reproduced exactly in plane stress.
A triangle that is not compressed keeps ``E``: tension stays linear up to cracking. The
secant modulus ``E_s = sigma(eps_eq) / eps_eq`` scales the triangle's whole constitutive
matrix (Poisson's ratio is kept).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LawTable:
    """The effective laws of a material table, flattened: material ``m`` follows the law at
    ``start[index[m]]:start[index[m] + 1]`` of ``strain`` and ``stress``, or none
    (``index[m] == -1``: linear)."""

    index: np.ndarray
    start: np.ndarray
    strain: np.ndarray
    stress: np.ndarray

    @classmethod
    def of(cls, table: tuple) -> LawTable:
        index = np.full(len(table), -1, dtype=np.int64)
        strains, stresses = [], []
        for m, mat in enumerate(table):
            if mat.nonlinear:
                index[m] = len(strains)
                strains.append(np.asarray(mat.law.strain, dtype=float))
                stresses.append(np.asarray(mat.law.stress, dtype=float))
        start = np.concatenate([[0], np.cumsum([len(s) for s in strains])]).astype(np.int64)
        def joined(parts):
            return np.concatenate(parts) if parts else np.zeros(0)

        return cls(index, start, joined(strains), joined(stresses))

    @property
    def any(self) -> bool:
        """Whether some material follows an effective law."""
        return bool((self.index >= 0).any())
