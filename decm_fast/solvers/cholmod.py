"""A minimal ctypes binding to CHOLMOD, the factorization of every solver.

scikit-sparse holds the GIL while CHOLMOD works, so threads cannot factorize distinct
elements at the same time through it. A ctypes call releases the GIL for its duration,
so this binding (analyze, factorize, rcond, solve; the integer API of CHOLMOD 3, which is
what SuiteSparse 5.x ships) lets a thread pool factorize distinct elements in parallel.

Each thread keeps its own ``cholmod_common``; a factor may be solved from any thread.
Printing by CHOLMOD is switched off through ``SuiteSparse_config.printf_func``, as the
library only logs. If the shared library cannot be loaded, :data:`AVAILABLE` is False and
:mod:`.factorization` falls back to scikit-sparse or SuperLU.

The matrix is read as CSR of its upper triangle (CSC of the lower triangle of its
transpose): an assembled stiffness is symmetric only to round-off, so the triangle read
decides the last digits.
"""

from __future__ import annotations

import ctypes as C
import ctypes.util
import threading

import numpy as np
import scipy.sparse as sp

from .. import kernels as K
from ..errors import SingularMatrixError

# A factor whose pivots span more than this (CHOLMOD's rcond: the squared ratio of the smallest
# to the largest diagonal entry of L, or |D| for LDL') belongs to a numerically singular
# matrix. Measured: a floating element's stiffness 3.6e-16; the 1e6-contrast scene's
# monolithic matrix 7.4e-8, its element interiors 2.9e-7; the other shipped scenes above 1e-5.
RCOND_MIN = 1e-13

# A block of at least this many right-hand sides is solved by the Numba kernel, which reads
# the factor's arrays in place (measured on a 2,946-DOF element interior: 256 columns 8.2 ms
# against CHOLMOD's 21.6 ms, 8 columns 0.48 against 0.36 ms, one column 0.38 against 0.13 ms).
# A factor kept as arrays (:meth:`CholmodFactor.keep_arrays`) solves everything in the kernels; its
# one-column kernel matched CHOLMOD's 50 us on a 458-DOF interior.
BLOCK_MIN = 16
# Offsets of cholmod_factor's fields in CHOLMOD 3.0 on LP64 (from its header), for that kernel:
# Perm, p, i, x, nz, is_ll, is_super; and of cholmod_common's ``supernodal``. Used only when
# the library says it is 3.0 and ``supernodal`` reads its default there.
_F_PERM, _F_P, _F_I, _F_X, _F_NZ, _F_IS_LL, _F_IS_SUPER = 16, 48, 56, 64, 80, 180, 184
_C_SUPERNODAL, _SIMPLICIAL, _AUTO = 48, 0, 1

_COMMON_BYTES = 16384  # sizeof(cholmod_common) is 2664 in CHOLMOD 3.0; leave ample room
_CHOLMOD_A = 0  # solve A x = b
_INT, _REAL, _DOUBLE = 0, 1, 0


class _Sparse(C.Structure):
    _fields_ = [("nrow", C.c_size_t), ("ncol", C.c_size_t), ("nzmax", C.c_size_t),
                ("p", C.c_void_p), ("i", C.c_void_p), ("nz", C.c_void_p), ("x", C.c_void_p),
                ("z", C.c_void_p), ("stype", C.c_int), ("itype", C.c_int), ("xtype", C.c_int),
                ("dtype", C.c_int), ("sorted", C.c_int), ("packed", C.c_int)]


class _Dense(C.Structure):
    _fields_ = [("nrow", C.c_size_t), ("ncol", C.c_size_t), ("nzmax", C.c_size_t),
                ("d", C.c_size_t), ("x", C.c_void_p), ("z", C.c_void_p), ("xtype", C.c_int),
                ("dtype", C.c_int)]


class _FactorHead(C.Structure):
    # the first two fields of cholmod_factor: its size, and the column where it failed
    _fields_ = [("n", C.c_size_t), ("minor", C.c_size_t)]


def _load():
    for name in ("libcholmod.so.3", ctypes.util.find_library("cholmod")):
        if not name:
            continue
        try:
            lib = C.CDLL(name)
        except OSError:
            continue
        if not hasattr(lib, "cholmod_analyze"):  # pragma: no cover
            continue
        lib.cholmod_analyze.restype = C.c_void_p
        lib.cholmod_analyze.argtypes = [C.POINTER(_Sparse), C.c_void_p]
        lib.cholmod_factorize.argtypes = [C.POINTER(_Sparse), C.c_void_p, C.c_void_p]
        lib.cholmod_rcond.restype = C.c_double
        lib.cholmod_rcond.argtypes = [C.c_void_p, C.c_void_p]
        lib.cholmod_solve.restype = C.POINTER(_Dense)
        lib.cholmod_solve.argtypes = [C.c_int, C.c_void_p, C.POINTER(_Dense), C.c_void_p]
        lib.cholmod_free_dense.argtypes = [C.POINTER(C.POINTER(_Dense)), C.c_void_p]
        lib.cholmod_free_factor.argtypes = [C.POINTER(C.c_void_p), C.c_void_p]
        lib.cholmod_start.argtypes = [C.c_void_p]
        lib.cholmod_version.argtypes = [C.c_void_p]
        try:
            config = C.CDLL(ctypes.util.find_library("suitesparseconfig")
                            or "libsuitesparseconfig.so.5")
            # struct SuiteSparse_config: malloc, calloc, realloc, free, printf, ...
            funcs = (C.c_void_p * 5).in_dll(config, "SuiteSparse_config")
            funcs[4] = None  # no printing from CHOLMOD
        except (OSError, ValueError):  # pragma: no cover - printing stays on
            pass
        return lib
    return None


_lib = _load()
AVAILABLE = _lib is not None
_local = threading.local()


def _common():
    c = getattr(_local, "common", None)
    if c is None:
        c = C.create_string_buffer(_COMMON_BYTES)
        _lib.cholmod_start(c)
        _local.common = c
    return c


def _layout() -> bool:
    """Whether the factor's fields are where :data:`_F_PERM` and the others say (3.0.x)."""
    if _lib is None:
        return False
    version = (C.c_int * 3)()
    _lib.cholmod_version(version)
    return tuple(version)[:2] == (3, 0) and \
        C.c_int.from_buffer(_common(), _C_SUPERNODAL).value == _AUTO


LAYOUT = _layout()  # the factor fields are read (block solves) and the kind can be set


class _Memory:
    """A NumPy view of memory CHOLMOD owns: its array interface, without ctypes' array
    types (``np.ctypeslib.as_array`` made a new one per call, with the GIL held, a
    twentieth of a distinct element's set-up)."""

    __slots__ = ("__array_interface__",)

    def __init__(self, address: int, count: int, typestr: str):
        self.__array_interface__ = {"data": (address, False), "shape": (count,),
                                    "typestr": typestr, "version": 3}


def _field(L: C.c_void_p, offset: int, typestr: str, count: int) -> np.ndarray:
    ptr = C.c_void_p.from_address(L.value + offset).value
    return np.asarray(_Memory(ptr, count, typestr))


def _ldl_arrays(L: C.c_void_p, n: int) -> tuple:
    """A simplicial LDL' factor's arrays, as :func:`kernels.ldl_solve` reads them in place
    (column pointers, rows, values, column counts, permutation): views (the kernel reads
    them only), valid while the factor lives."""
    p = _field(L, _F_P, "<i4", n + 1)
    nz = _field(L, _F_NZ, "<i4", n)
    size = int((p[:n] + nz).max(initial=0))  # the end of the last column in i and x
    return p, _field(L, _F_I, "<i4", size), _field(L, _F_X, "<f8", size), nz, \
        _field(L, _F_PERM, "<i4", n)


class CholmodFactor:
    """CHOLMOD factorization of a symmetric positive definite sparse matrix (GIL-free)."""

    def __init__(self, A, simplicial: bool = False):
        """``A``: a scipy sparse matrix, or the arrays ``(indptr, indices, data)`` of a CSR
        with sorted columns (an element's interior, built by a kernel: scipy's checks of
        them cost as much as a small factorization).

        ``simplicial``: a simplicial factor whatever its size (an element's interior).
        CHOLMOD's own choice, supernodal from some 2,000 DOFs, took twice as long to
        factorize and to solve for a block on single-threaded BLAS (measured on crack-tip
        elements of 2,700-3,400 DOFs: 5-7 ms against 10-15 ms each)."""
        if sp.issparse(A):
            A = sp.csr_matrix(A)
            A.sort_indices()
            A = (A.indptr, A.indices, A.data)
        # CSR of a symmetric matrix is the CSC of its transpose; CHOLMOD reads only the
        # lower triangle (stype = -1), so the full matrix can be passed as it is.
        self._keep = (np.ascontiguousarray(A[0], dtype=np.int32),
                      np.ascontiguousarray(A[1], dtype=np.int32),
                      np.ascontiguousarray(A[2], dtype=np.float64))
        p, i, x = self._keep
        self.n = len(p) - 1
        S = _Sparse(self.n, self.n, len(x), p.ctypes.data, i.ctypes.data, None, x.ctypes.data,
                    None, -1, _INT, _REAL, _DOUBLE, 1, 1)
        common = _common()
        mode = C.c_int.from_buffer(common, _C_SUPERNODAL)
        auto = mode.value
        if simplicial and LAYOUT:
            mode.value = _SIMPLICIAL
        try:
            self._L = C.c_void_p(_lib.cholmod_analyze(C.byref(S), common))
        finally:
            mode.value = auto
        if not self._L.value:
            raise MemoryError("CHOLMOD could not analyse the matrix")
        _lib.cholmod_factorize(C.byref(S), self._L, common)
        head = _FactorHead.from_address(self._L.value)
        self.rcond = _lib.cholmod_rcond(self._L, common)
        if head.minor < head.n:
            self.free()
            raise SingularMatrixError(f"the matrix is not positive definite (column {head.minor})")
        if not self.rcond >= RCOND_MIN:
            self.free()
            # a stiffness with a free rigid-body motion factorizes with round-off pivots
            raise SingularMatrixError(f"the matrix is numerically singular (pivot ratio "
                                      f"{self.rcond:.1e} < {RCOND_MIN:g})")
        self._keep = None  # CHOLMOD holds its own copy of the factor
        self._views = None  # the factor's arrays for the kernels, found at their first use
        self._block_ready = LAYOUT and not (
            C.c_int.from_address(self._L.value + _F_IS_SUPER).value
            or C.c_int.from_address(self._L.value + _F_IS_LL).value)

    def _solve(self, system: int, b: np.ndarray) -> np.ndarray:
        if self._L is None:
            raise RuntimeError("CHOLMOD's factor was freed (keep_arrays): solve with the "
                               "kernels")
        b = np.asarray(b, dtype=np.float64)
        vec = b.ndim == 1
        B = np.asfortranarray(b.reshape(self.n, -1))
        ncol = B.shape[1]
        D = _Dense(self.n, ncol, self.n * ncol, self.n, B.ctypes.data, None, _REAL, _DOUBLE)
        common = _common()
        X = _lib.cholmod_solve(system, self._L, C.byref(D), common)
        if not X:
            raise MemoryError("CHOLMOD could not solve")
        ptr = C.cast(X.contents.x, C.POINTER(C.c_double))
        # CHOLMOD's result is in column order: a plain copy of it, returned as its transpose
        # (a column-ordered array), costs a third of a copy into row order
        out = np.asarray(_Memory(C.cast(ptr, C.c_void_p).value, ncol * self.n, "<f8")) \
            .reshape(ncol, self.n).copy().T
        _lib.cholmod_free_dense(C.byref(X), common)
        return out[:, 0] if vec else out

    @property
    def block_kernel(self) -> bool:
        """Whether blocks of :data:`BLOCK_MIN` or more columns go to the Numba kernel (a
        simplicial LDL' factor, whose arrays it reads in place)."""
        return self._block_ready

    def cholmod_solve(self, b: np.ndarray) -> np.ndarray:
        """``A^-1 b`` by CHOLMOD itself, whatever the number of columns."""
        return self._solve(_CHOLMOD_A, b)

    def __call__(self, b: np.ndarray) -> np.ndarray:
        """``A^-1 b`` for a vector or a block of columns."""
        if self._L is None:  # the arrays only (:meth:`keep_arrays`): the kernels solve
            b = np.asarray(b, dtype=np.float64)
            if b.ndim == 1:
                return K.ldl_solve_vector(*self._views, b)
            if b.shape[1] == 1:
                return K.ldl_solve_vector(*self._views, b[:, 0])[:, None]
            return K.ldl_solve(*self._views, b)
        if self._block_ready and b.ndim == 2 and b.shape[1] >= BLOCK_MIN:
            return K.ldl_solve(*self._arrays(), np.asarray(b, dtype=np.float64))
        return self._solve(_CHOLMOD_A, b)

    def keep_arrays(self) -> None:
        """Keep a copy of the factor's arrays (L, D and the permutation) and free CHOLMOD's
        factor, whose symbolic arrays and allocation add a tenth (30 MB of a 64 x 64 grid of
        distinct elements); every solve then runs in the kernels, the one-column ones as
        fast as CHOLMOD's (50 us on a 458-DOF interior). A :attr:`block_kernel` factor only."""
        if self._L is None or not self._block_ready:
            return
        self._views = tuple(np.array(a) for a in self._arrays())
        _lib.cholmod_free_factor(C.byref(self._L), _common())
        self._L = None

    def _arrays(self) -> tuple:
        # views of memory that stays where it is while the factor lives, found once
        if self._views is None:
            self._views = _ldl_arrays(self._L, self.n)
        return self._views

    def half_solve(self, b: np.ndarray) -> np.ndarray:
        """``D^-1/2 L^-1 P b`` for a block of columns (a :attr:`block_kernel` factor only):
        ``W' W`` of it is ``b' A^-1 b``."""
        return K.ldl_half_solve(*self._arrays(), np.asarray(b, dtype=np.float64))

    def free(self):
        if getattr(self, "_L", None) is not None and self._L.value:
            self._views = None
            _lib.cholmod_free_factor(C.byref(self._L), _common())
            self._L = None

    def __del__(self):
        if _lib is not None:
            self.free()
