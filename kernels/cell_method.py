"""Cell Method kernels on triangles: constitutive matrices, operators, stiffness, loads, stresses.

On a triangle the Cell Method stiffness equals the P1 (constant strain) stiffness, whatever
the dual cell (barycentric or Voronoi): the force on a dual cell depends only on the midpoints
of the two primal edges its boundary joins. The dual changes the tributary areas only.

Degrees of freedom are interleaved: node ``n`` carries ``2n`` (x) and ``2n + 1`` (y). Strains
use the engineering shear strain, ``[exx, eyy, gxy]``.
"""

import numpy as np
from numba import float64, int64, types

from ._jit import f1, f2, f3, i1, i2, jit, prange


@jit(f3(f1, f1, int64))
def constitutive_matrices(E, nu, plane_strain):
    """Plane-stress (``plane_strain == 0``) or plane-strain D matrices, one per material."""
    n = E.shape[0]
    D = np.zeros((n, 3, 3))
    for m in range(n):
        if plane_strain:
            c = E[m] / ((1.0 + nu[m]) * (1.0 - 2.0 * nu[m]))
            D[m, 0, 0] = c * (1.0 - nu[m])
            D[m, 1, 1] = c * (1.0 - nu[m])
            D[m, 0, 1] = c * nu[m]
            D[m, 1, 0] = c * nu[m]
            D[m, 2, 2] = c * (1.0 - 2.0 * nu[m]) / 2.0
        else:
            c = E[m] / (1.0 - nu[m] * nu[m])
            D[m, 0, 0] = c
            D[m, 1, 1] = c
            D[m, 0, 1] = c * nu[m]
            D[m, 1, 0] = c * nu[m]
            D[m, 2, 2] = c * (1.0 - nu[m]) / 2.0
    return D


@jit(float64(int64, f2, i2, f2))
def _operator_into(t, points, triangles, B):
    """The strain-displacement operator of triangle ``t`` into ``B`` (3, 6, zero where it
    has no entries); returns the triangle's signed area."""
    i, j, k = triangles[t, 0], triangles[t, 1], triangles[t, 2]
    xi, yi = points[i, 0], points[i, 1]
    xj, yj = points[j, 0], points[j, 1]
    xk, yk = points[k, 0], points[k, 1]
    two_a = (xj - xi) * (yk - yi) - (xk - xi) * (yj - yi)
    b0, b1, b2 = yj - yk, yk - yi, yi - yj
    c0, c1, c2 = xk - xj, xi - xk, xj - xi
    inv = 1.0 / two_a
    B[0, 0] = b0 * inv
    B[0, 2] = b1 * inv
    B[0, 4] = b2 * inv
    B[1, 1] = c0 * inv
    B[1, 3] = c1 * inv
    B[1, 5] = c2 * inv
    B[2, 0] = c0 * inv
    B[2, 1] = b0 * inv
    B[2, 2] = c1 * inv
    B[2, 3] = b1 * inv
    B[2, 4] = c2 * inv
    B[2, 5] = b2 * inv
    return 0.5 * two_a


@jit(types.void(int64, f2, i2, f1, f3))
def _triangle_operator(t, points, triangles, area, B):
    """Signed area and strain-displacement operator of triangle ``t``, into its slots."""
    area[t] = _operator_into(t, points, triangles, B[t])


# Triangles per parallel iteration of triangle_forces: each iteration allocates its small
# work arrays once (an allocation per triangle tripled the kernel's time).
FORCE_BLOCK = 256


@jit(f3(f2, i2, i1, f3, float64, f2, int64, int64), parallel=True)
def triangle_forces(points, triangles, index, D, thickness, u, lo, hi):
    """The nodal forces ``thickness A B^T D B u_t`` (hi - lo, 6, c) of triangles lo .. hi,
    for the c columns of ``u`` (2N, c), with no stiffness stored: the matrix-free product
    of the equilibrium check. Triangle t's constitutive matrix is ``D[index[t]]``."""
    c = u.shape[1]
    m = hi - lo
    out = np.empty((m, 6, c))
    for blk in prange((m + FORCE_BLOCK - 1) // FORCE_BLOCK):
        B = np.zeros((3, 6))
        ue = np.empty(6)
        for q in range(blk * FORCE_BLOCK, min(m, (blk + 1) * FORCE_BLOCK)):
            t = lo + q
            w = thickness * _operator_into(t, points, triangles, B)  # signed, as assembled
            Dt = D[index[t]]
            for col in range(c):
                for v in range(3):
                    n = triangles[t, v]
                    ue[2 * v] = u[2 * n, col]
                    ue[2 * v + 1] = u[2 * n + 1, col]
                e0 = B[0, 0] * ue[0] + B[0, 2] * ue[2] + B[0, 4] * ue[4]
                e1 = B[1, 1] * ue[1] + B[1, 3] * ue[3] + B[1, 5] * ue[5]
                e2 = (B[2, 0] * ue[0] + B[2, 1] * ue[1] + B[2, 2] * ue[2] + B[2, 3] * ue[3]
                      + B[2, 4] * ue[4] + B[2, 5] * ue[5])
                s0 = w * (Dt[0, 0] * e0 + Dt[0, 1] * e1 + Dt[0, 2] * e2)
                s1 = w * (Dt[1, 0] * e0 + Dt[1, 1] * e1 + Dt[1, 2] * e2)
                s2 = w * (Dt[2, 0] * e0 + Dt[2, 1] * e1 + Dt[2, 2] * e2)
                for j in range(6):
                    out[q, j, col] = B[0, j] * s0 + B[1, j] * s1 + B[2, j] * s2
    return out


@jit(types.void(i2, int64, f3, f2))
def scatter_forces(triangles, lo, F, out):
    """``out[dof] += F`` for the triangle forces ``F`` of triangles lo .. (serial: nodes are
    shared, so the sums are made in one fixed order, the same for any number of threads)."""
    m, _, c = F.shape
    for q in range(m):
        t = lo + q
        for v in range(3):
            n = triangles[t, v]
            for col in range(c):
                out[2 * n, col] += F[q, 2 * v, col]
                out[2 * n + 1, col] += F[q, 2 * v + 1, col]


@jit(types.void(i1, i1, i1, f3, f2), parallel=True)
def gather_forces(inc_ptr, inc_tri, inc_loc, F, out):
    """``out[dof] += F`` for the forces ``F`` of all triangles, node by node in parallel:
    each node sums its triangles' forces in triangle order (the incidence of
    :func:`node_triangles`), so the sums are :func:`scatter_forces`' bit for bit, for any
    number of threads."""
    c = F.shape[2]
    for n in prange(inc_ptr.shape[0] - 1):
        for q in range(inc_ptr[n], inc_ptr[n + 1]):
            t = inc_tri[q]
            a = inc_loc[q]
            for col in range(c):
                out[2 * n, col] += F[t, 2 * a, col]
                out[2 * n + 1, col] += F[t, 2 * a + 1, col]


@jit(types.Tuple((f1, f3))(f2, i2), parallel=True)
def triangle_operators(points, triangles):
    """Signed areas and strain-displacement operators ``B`` (M, 3, 6) of the triangles."""
    M = triangles.shape[0]
    area = np.empty(M)
    B = np.zeros((M, 3, 6))
    for t in prange(M):
        _triangle_operator(t, points, triangles, area, B)
    return area, B


@jit(types.Tuple((f1, f3))(f2, i2))
def triangle_operators_serial(points, triangles):
    """:func:`triangle_operators` in the calling thread, for element matrices built in a
    thread pool (a parallel kernel called from several threads at once oversubscribes the
    cores: measured up to 13 ms for one 1,600-node element, against 1 ms)."""
    M = triangles.shape[0]
    area = np.empty(M)
    B = np.zeros((M, 3, 6))
    for t in range(M):
        _triangle_operator(t, points, triangles, area, B)
    return area, B


@jit(f2(f2, i2, f1, int64), parallel=True)
def tributary_weights(points, triangles, area, voronoi):
    """Share of each triangle's area given to each of its vertices' dual cells (M, 3).

    Barycentric dual: A/3 each. Voronoi dual: ``(|e_ij|^2 cot(theta_k) + |e_ik|^2 cot(theta_j))/8``,
    which is negative at the two vertices next to an obtuse angle.
    """
    M = triangles.shape[0]
    w = np.empty((M, 3))
    for t in prange(M):
        if not voronoi:
            w[t, 0] = area[t] / 3.0
            w[t, 1] = area[t] / 3.0
            w[t, 2] = area[t] / 3.0
            continue
        two_a = 2.0 * area[t]
        for a in range(3):
            i = triangles[t, a]
            j = triangles[t, (a + 1) % 3]
            k = triangles[t, (a + 2) % 3]
            # cot of the angle at k (opposite edge ij) and at j (opposite edge ik)
            cot_k = ((points[i, 0] - points[k, 0]) * (points[j, 0] - points[k, 0])
                     + (points[i, 1] - points[k, 1]) * (points[j, 1] - points[k, 1])) / two_a
            cot_j = ((points[i, 0] - points[j, 0]) * (points[k, 0] - points[j, 0])
                     + (points[i, 1] - points[j, 1]) * (points[k, 1] - points[j, 1])) / two_a
            lij = (points[i, 0] - points[j, 0]) ** 2 + (points[i, 1] - points[j, 1]) ** 2
            lik = (points[i, 0] - points[k, 0]) ** 2 + (points[i, 1] - points[k, 1]) ** 2
            w[t, a] = (lij * cot_k + lik * cot_j) / 8.0
    return w


@jit(f1(int64, i2, f2))
def nodal_tributary_areas(n_nodes, triangles, weights):
    """Area of each node's dual cell: the sum of its triangles' shares (serial scatter)."""
    A = np.zeros(n_nodes)
    for t in range(triangles.shape[0]):
        for a in range(3):
            A[triangles[t, a]] += weights[t, a]
    return A


@jit(f1(int64, i2, f1, f3, i1, f3, f2, float64))
def thermal_load(n_nodes, triangles, area, B, material, D, eps0, thickness):
    """Nodal forces ``t A B^T D eps0`` of an imposed (thermal) strain, summed per node."""
    f = np.zeros(2 * n_nodes)
    for t in range(triangles.shape[0]):
        Dm = D[material[t]]
        s0 = np.zeros(3)
        for k in range(3):
            for m in range(3):
                s0[k] += Dm[k, m] * eps0[t, m]
        w = thickness * area[t]
        for a in range(3):
            n = triangles[t, a]
            for c in range(2):
                s = 0.0
                for k in range(3):
                    s += B[t, k, 2 * a + c] * s0[k]
                f[2 * n + c] += w * s
    return f


@jit(types.void(int64, i2, f2, f1, f2, f1))
def mechanical_strain_into(t, triangles, Bt, u, eps0, e):
    """``e = Bt u - eps0``: triangle t's strain (``Bt`` its operator) less the imposed one."""
    for k in range(3):
        e[k] = 0.0
    for a in range(3):
        n = triangles[t, a]
        for c in range(2):
            ua = u[2 * n + c]
            for k in range(3):
                e[k] += Bt[k, 2 * a + c] * ua
    for k in range(3):
        e[k] -= eps0[t, k]


@jit(f2(i2, f3, i1, f3, f1, f2), parallel=True)
def triangle_stresses(triangles, B, material, D, u, eps0):
    """Constant stress ``D (B u - eps0)`` of each triangle, as (sxx, syy, sxy)."""
    M = triangles.shape[0]
    S = np.empty((M, 3))
    for t in prange(M):
        e = np.empty(3)
        mechanical_strain_into(t, triangles, B[t], u, eps0, e)
        Dm = D[material[t]]
        for k in range(3):
            S[t, k] = Dm[k, 0] * e[0] + Dm[k, 1] * e[1] + Dm[k, 2] * e[2]
    return S


@jit(f2(f2, i2, i1, f3, f1, f2), parallel=True)
def triangle_stresses_at(points, triangles, material, D, u, eps0):
    """:func:`triangle_stresses` bit for bit, each ``B`` made on the way, none stored."""
    M = triangles.shape[0]
    S = np.empty((M, 3))
    for blk in prange((M + FORCE_BLOCK - 1) // FORCE_BLOCK):
        B, e = np.zeros((3, 6)), np.empty(3)
        for t in range(blk * FORCE_BLOCK, min(M, (blk + 1) * FORCE_BLOCK)):
            _operator_into(t, points, triangles, B)
            mechanical_strain_into(t, triangles, B, u, eps0, e)
            Dm = D[material[t]]
            for k in range(3):
                S[t, k] = Dm[k, 0] * e[0] + Dm[k, 1] * e[1] + Dm[k, 2] * e[2]
    return S


@jit(f2(f2), parallel=True)
def principal_stresses(stress):
    """Principal stresses ``s1 >= s2`` and the angle of s1 from the x axis (rad, -pi/2..pi/2)."""
    M = stress.shape[0]
    P = np.empty((M, 3))
    for t in prange(M):
        sxx, syy, sxy = stress[t, 0], stress[t, 1], stress[t, 2]
        c = 0.5 * (sxx + syy)
        r = np.sqrt((0.5 * (sxx - syy)) ** 2 + sxy * sxy)
        P[t, 0] = c + r
        P[t, 1] = c - r
        P[t, 2] = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    return P


@jit(f2(int64, i2, f2, f1))
def nodal_average(n_nodes, triangles, values, weights):
    """Weighted average at the nodes of per-triangle values (serial scatter, for plots)."""
    k = values.shape[1]
    acc = np.zeros((n_nodes, k))
    wsum = np.zeros(n_nodes)
    for t in range(triangles.shape[0]):
        for a in range(3):
            n = triangles[t, a]
            wsum[n] += weights[t]
            for c in range(k):
                acc[n, c] += weights[t] * values[t, c]
    for n in range(n_nodes):
        if wsum[n] != 0.0:
            for c in range(k):
                acc[n, c] /= wsum[n]
    return acc


# ---------------------------------------------------------------------------------------------
# CSR assembly without triplets: each node assembles its own two rows
# ---------------------------------------------------------------------------------------------


@jit(types.Tuple((i1, i1, i1))(int64, i2))
def node_triangles(n_nodes, triangles):
    """Node-to-triangle incidence: (pointer, triangle, local vertex) in triangle order."""
    M = triangles.shape[0]
    ptr = np.zeros(n_nodes + 1, dtype=np.int64)
    for t in range(M):
        for a in range(3):
            ptr[triangles[t, a] + 1] += 1
    for n in range(n_nodes):
        ptr[n + 1] += ptr[n]
    fill = ptr[:-1].copy()
    tri = np.empty(3 * M, dtype=np.int64)
    loc = np.empty(3 * M, dtype=np.int64)
    for t in range(M):
        for a in range(3):
            n = triangles[t, a]
            tri[fill[n]] = t
            loc[fill[n]] = a
            fill[n] += 1
    return ptr, tri, loc


@jit(int64(int64, i2, i1, i1, i1))
def _neighbours(n, triangles, inc_ptr, inc_tri, out):
    """Sorted distinct nodes of the triangles around node n, written to out; their count."""
    k = 0
    for q in range(inc_ptr[n], inc_ptr[n + 1]):
        t = inc_tri[q]
        for a in range(3):
            m = triangles[t, a]
            # insertion into the sorted prefix, skipping duplicates
            j = k - 1
            while j >= 0 and out[j] > m:
                j -= 1
            if j >= 0 and out[j] == m:
                continue
            for i in range(k, j + 1, -1):
                out[i] = out[i - 1]
            out[j + 1] = m
            k += 1
    return k


@jit(types.void(int64, i2, f1, f3, i1, f3, float64, i1, i1, i1, i1, i1, i1, f1))
def _node_rows(n, triangles, area, B, material, D, thickness, inc_ptr, inc_tri, inc_loc, nb_ptr,
               nb, indptr, data):
    """Rows 2n and 2n+1 of the stiffness: node n's share of each triangle around it."""
    deg = nb_ptr[n + 1] - nb_ptr[n]
    r0 = indptr[2 * n]
    r1 = indptr[2 * n + 1]
    for j in range(2 * deg):
        data[r0 + j] = 0.0
        data[r1 + j] = 0.0
    for q in range(inc_ptr[n], inc_ptr[n + 1]):
        t = inc_tri[q]
        a = inc_loc[q]
        Dm = D[material[t]]
        w = thickness * area[t]
        # where the triangle's three nodes sit in node n's (sorted) neighbour list
        k0 = nb_ptr[n]
        p0 = k0
        while nb[p0] != triangles[t, 0]:
            p0 += 1
        p1 = k0
        while nb[p1] != triangles[t, 1]:
            p1 += 1
        p2 = k0
        while nb[p2] != triangles[t, 2]:
            p2 += 1
        for c in range(2):
            # row (2a + c) of B^T D B for triangle t
            db0 = Dm[0, 0] * B[t, 0, 2 * a + c] + Dm[1, 0] * B[t, 1, 2 * a + c] \
                + Dm[2, 0] * B[t, 2, 2 * a + c]
            db1 = Dm[0, 1] * B[t, 0, 2 * a + c] + Dm[1, 1] * B[t, 1, 2 * a + c] \
                + Dm[2, 1] * B[t, 2, 2 * a + c]
            db2 = Dm[0, 2] * B[t, 0, 2 * a + c] + Dm[1, 2] * B[t, 1, 2 * a + c] \
                + Dm[2, 2] * B[t, 2, 2 * a + c]
            row = r0 if c == 0 else r1
            for b in range(3):
                k = p0 if b == 0 else (p1 if b == 1 else p2)
                pos = row + 2 * (k - k0)
                for d in range(2):
                    col = 2 * b + d
                    data[pos + d] += w * (db0 * B[t, 0, col] + db1 * B[t, 1, col]
                                          + db2 * B[t, 2, col])


@jit(i1(i1))
def _offsets(counts):
    """Exclusive prefix sums: ``[0, c0, c0 + c1, ...]``."""
    out = np.zeros(counts.shape[0] + 1, dtype=np.int64)
    for i in range(counts.shape[0]):
        out[i + 1] = out[i] + counts[i]
    return out


@jit(types.Tuple((i1, i1, f1))(i1))
def _csr_arrays(deg):
    """CSR arrays to fill: node n's rows 2n and 2n+1 each hold its 2 deg[n] columns."""
    n_nodes = deg.shape[0]
    indptr = np.zeros(2 * n_nodes + 1, dtype=np.int64)
    for n in range(n_nodes):
        indptr[2 * n + 1] = indptr[2 * n] + 2 * deg[n]
        indptr[2 * n + 2] = indptr[2 * n + 1] + 2 * deg[n]
    return indptr, np.empty(indptr[2 * n_nodes], dtype=np.int64), np.empty(indptr[2 * n_nodes])


@jit(types.void(int64, i1, i1, i1, i1, i1))
def _node_indices(n, deg, nb_ptr, nb, indptr, indices):
    """Column indices of rows 2n and 2n+1: both components of every neighbour, sorted."""
    for c in range(2):
        r = indptr[2 * n + c]
        for j in range(deg[n]):
            indices[r + 2 * j] = 2 * nb[nb_ptr[n] + j]
            indices[r + 2 * j + 1] = 2 * nb[nb_ptr[n] + j] + 1


@jit(types.void(int64, i2, f1, f3, i1, f3, float64, i1, i1, i1, i1, i1, i1, i1, i1, f1))
def _node_csr(n, triangles, area, B, material, D, thickness, inc_ptr, inc_tri, inc_loc, deg,
              nb_ptr, nb, indptr, indices, data):
    """Rows 2n and 2n+1 of the stiffness: their column indices and values."""
    _node_indices(n, deg, nb_ptr, nb, indptr, indices)
    _node_rows(n, triangles, area, B, material, D, thickness, inc_ptr, inc_tri, inc_loc, nb_ptr,
               nb, indptr, data)


@jit(types.Tuple((i1, i1, f1))(int64, i2, f1, f3, i1, f3, float64), parallel=True)
def assemble_csr(n_nodes, triangles, area, B, material, D, thickness):
    """The P1 stiffness straight into CSR (sorted, no duplicates), in parallel over nodes.

    Each node computes its own two rows from the triangles around it, so there are no
    scatter races and the sums are in the same order for any number of threads.
    """
    inc_ptr, inc_tri, inc_loc = node_triangles(n_nodes, triangles)
    # a node in k triangles has at most 2k + 1 distinct nodes around it (itself included;
    # k + 2 unless the domain pinches there): find them once, into slots of that size,
    # then compact
    wide_ptr = 2 * inc_ptr + np.arange(n_nodes + 1)
    wide = np.empty(wide_ptr[n_nodes], dtype=np.int64)
    deg = np.zeros(n_nodes, dtype=np.int64)
    for n in prange(n_nodes):
        deg[n] = _neighbours(n, triangles, inc_ptr, inc_tri, wide[wide_ptr[n]:wide_ptr[n + 1]])
    nb_ptr = _offsets(deg)
    nb = np.empty(nb_ptr[n_nodes], dtype=np.int64)
    for n in prange(n_nodes):
        for j in range(deg[n]):
            nb[nb_ptr[n] + j] = wide[wide_ptr[n] + j]
    indptr, indices, data = _csr_arrays(deg)
    for n in prange(n_nodes):
        _node_csr(n, triangles, area, B, material, D, thickness, inc_ptr, inc_tri, inc_loc,
                  deg, nb_ptr, nb, indptr, indices, data)
    return indptr, indices, data


@jit(types.Tuple((i1, i1, f1))(int64, i2, f1, f3, i1, f3, float64))
def assemble_csr_serial(n_nodes, triangles, area, B, material, D, thickness):
    """:func:`assemble_csr` in one thread, for element matrices built in a thread pool.

    The same entries, summed in the same order (each one over its triangles in triangle
    order), so the result is bit for bit the parallel kernel's. The values are computed
    triangle by triangle in this loop body rather than by the per-node helper, called with
    a dozen array arguments per node: on a 262-node element, in turns, 0.32-0.38 ms here
    against 0.55-0.64 ms through the helpers."""
    M = triangles.shape[0]
    inc_ptr, inc_tri, inc_loc = node_triangles(n_nodes, triangles)
    # every node's sorted distinct neighbours (itself included), in slots of 2k + 1
    wide_ptr = 2 * inc_ptr + np.arange(n_nodes + 1)
    wide = np.empty(wide_ptr[n_nodes], dtype=np.int64)
    deg = np.zeros(n_nodes, dtype=np.int64)
    for n in range(n_nodes):
        deg[n] = _neighbours(n, triangles, inc_ptr, inc_tri, wide[wide_ptr[n]:wide_ptr[n + 1]])
    indptr = np.zeros(2 * n_nodes + 1, dtype=np.int64)
    for n in range(n_nodes):
        indptr[2 * n + 1] = indptr[2 * n] + 2 * deg[n]
        indptr[2 * n + 2] = indptr[2 * n + 1] + 2 * deg[n]
    indices = np.empty(indptr[2 * n_nodes], dtype=np.int64)
    data = np.zeros(indptr[2 * n_nodes])
    for n in range(n_nodes):
        for c in range(2):
            r = indptr[2 * n + c]
            for j in range(deg[n]):
                indices[r + 2 * j] = 2 * wide[wide_ptr[n] + j]
                indices[r + 2 * j + 1] = 2 * wide[wide_ptr[n] + j] + 1
    pos = np.empty(3, dtype=np.int64)
    for t in range(M):
        mt = material[t]
        w = thickness * area[t]
        for a in range(3):
            n = triangles[t, a]
            base = wide_ptr[n]
            for b in range(3):
                p = base
                while wide[p] != triangles[t, b]:
                    p += 1
                pos[b] = p - base
            for c in range(2):
                s = 2 * a + c
                db0 = D[mt, 0, 0] * B[t, 0, s] + D[mt, 1, 0] * B[t, 1, s] \
                    + D[mt, 2, 0] * B[t, 2, s]
                db1 = D[mt, 0, 1] * B[t, 0, s] + D[mt, 1, 1] * B[t, 1, s] \
                    + D[mt, 2, 1] * B[t, 2, s]
                db2 = D[mt, 0, 2] * B[t, 0, s] + D[mt, 1, 2] * B[t, 1, s] \
                    + D[mt, 2, 2] * B[t, 2, s]
                row = indptr[2 * n + c]
                for b in range(3):
                    q = row + 2 * pos[b]
                    for d in range(2):
                        col = 2 * b + d
                        data[q + d] += w * (db0 * B[t, 0, col] + db1 * B[t, 1, col]
                                            + db2 * B[t, 2, col])
    return indptr, indices, data
