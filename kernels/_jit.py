"""The JIT policy of decm_fast: the only module that sets Numba's options.

- ``cache=True``: compiled kernels are written next to the sources, so a warm start loads
  them instead of compiling.
- explicit signatures: compilation happens once, at import, for the only types the callers
  ever pass (C-contiguous float64 and int64 arrays), and never again inside a solve.
- ``error_model="numpy"``: division follows IEEE rules instead of raising, as NumPy does.
- ``parallel`` kernels use ``prange`` where each iteration writes only its own slots, so a
  result does not depend on the number of threads.

The array types of those signatures are defined here too, once for every kernel module.
"""

import numba
from numba import float64, int64, types

_OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy", "fastmath": False}

# C-contiguous arrays: f = float64, i = int64, b = bool; the digit is the dimension
f1 = float64[::1]
f2 = float64[:, ::1]
f3 = float64[:, :, ::1]
i1 = int64[::1]
i2 = int64[:, ::1]
i4 = types.int32[::1]  # CSR index arrays as scipy builds them
b1 = types.boolean[::1]


def jit(signature, parallel=False):
    """Compile eagerly with the project's options for one explicit signature."""
    return numba.njit(signature, parallel=parallel, **_OPTIONS)


prange = numba.prange
