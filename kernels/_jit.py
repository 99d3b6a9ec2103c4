"""The JIT policy of decm_fast: the only module that sets Numba's options.

- ``cache=True``: compiled kernels are written next to the sources, so a warm start loads
  them instead of compiling.
- explicit signatures: compilation happens once, at import, for the only types the wrappers
  ever pass (C-contiguous float64 and int64 arrays), and never again inside a solve.
- ``error_model="numpy"``: division follows IEEE rules instead of raising, as NumPy does.
- ``parallel`` kernels use ``prange`` where each iteration writes only its own slots, so a
  result does not depend on the number of threads.
"""

import numba

_OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy", "fastmath": False}


def jit(signature, parallel=False):
    """Compile eagerly with the project's options for one explicit signature."""
    return numba.njit(signature, parallel=parallel, **_OPTIONS)


prange = numba.prange
