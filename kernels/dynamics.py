"""Kernels of the explicit dynamic run: nodal masses, internal forces element by element,
and the central-difference update (Section 4 of the paper, Eqs. 7-9).

Every parallel loop writes only its own slots: an element's local forces, a DOF's sum (in
a fixed order), a DOF's update. The results are the same for any number of threads.
"""

import numpy as np
from numba import float64, int64, types

from ._jit import f1, f2, f3, i1, i2, i4, jit, prange

# DOFs per partial sum of the energies: fixed, so the sums do not depend on the threads
ENERGY_BLOCK = 4096


@jit(f1(i1, i1, f1), parallel=True)
def lumped_masses(inc_ptr, inc_tri, tri_mass):
    """Each node's mass: a third of each of its triangles' masses (the barycentric dual
    cell's share), summed in triangle order (``inc_ptr``, ``inc_tri``: the node-triangle
    incidence of :func:`~kernels.cell_method.node_triangles`)."""
    n = inc_ptr.shape[0] - 1
    m = np.zeros(n)
    for i in prange(n):
        s = 0.0
        for q in range(inc_ptr[i], inc_ptr[i + 1]):
            s += tri_mass[inc_tri[q]]
        m[i] = s / 3.0
    return m


# Elements one pass over a stiffness's entries multiplies at once in element_forces: each
# entry is read once for all of them, and the lanes vectorize without reordering any sum.
FORCE_LANES = 8


@jit(types.void(i4, i4, i4, i4, i1, i4, f1, i4, i4, f1, i4, i4, i1, f1, f1, f1),
     parallel=True)
def element_forces(block_type, block_first, block_count, type_n, type_row, type_upper,
                   diagonal, indptr, indices, data, dofs, target, type_start, u, f, shared):
    """The forces ``K_t u[D_e]`` of every element, elements of one stiffness ``K_t`` in
    blocks of up to :data:`FORCE_LANES`: one call for the whole mesh, in parallel over the
    blocks, each block gathering its elements' displacements into a local array.

    Stiffness t (``type_n[t]`` DOFs) is CSR rows ``indptr[type_row[t] + a]`` (int32,
    positions into ``indices`` and ``data`` of all the stiffnesses one after the other):
    the whole matrix, or where ``type_upper[t]`` (an element of its own stiffness, whose
    entries are the largest stream of a grid of distinct elements) its strict upper
    triangle, each entry acting on its row and its column so that it is read once for
    both, with its diagonal in ``diagonal[type_row[t] + a]``. The stiffness of several
    elements stays in cache: read whole, each entry serves all the elements of a block at
    once (the lanes vectorize without reordering any sum). Its elements' DOF tables lie in
    ``dofs`` from ``type_start[t]``, element after element. Block b holds the
    ``block_count[b]`` elements of stiffness ``block_type[b]`` from its element
    ``block_first[b]``.

    Where the table's entry ``target`` is a DOF (>= 0: no other element has it) the force
    goes to ``f`` there, its only writer; else (``-1 - s``) to slot s of ``shared``, which
    :func:`gather_shared` sums on the DOFs that elements share (twin nodes merged)."""
    for blk in prange(block_type.shape[0]):
        t = block_type[blk]
        n = type_n[t]
        ne = block_count[blk]
        base = type_start[t] + block_first[blk] * n
        row = type_row[t]
        if type_upper[t]:
            u1 = np.empty(n)
            y1 = np.empty(n)
            for a in range(n):
                x = u[dofs[base + a]]
                u1[a] = x
                y1[a] = diagonal[row + a] * x
            for a in range(n):
                ua = u1[a]
                x = 0.0
                for k in range(indptr[row + a], indptr[row + a + 1]):
                    c = indices[k]
                    w = data[k]
                    x += w * u1[c]
                    y1[c] += w * ua
                y1[a] += x
            for a in range(n):
                g = target[base + a]
                if g >= 0:
                    f[g] = y1[a]
                else:
                    shared[-1 - g] = y1[a]
            continue
        ue = np.zeros((n, FORCE_LANES))
        acc = np.empty(FORCE_LANES)
        for j in range(ne):
            for a in range(n):
                ue[a, j] = u[dofs[base + j * n + a]]
        for a in range(n):
            for j in range(FORCE_LANES):
                acc[j] = 0.0
            for k in range(indptr[row + a], indptr[row + a + 1]):
                w = data[k]
                c = indices[k]
                for j in range(FORCE_LANES):
                    acc[j] += w * ue[c, j]
            for j in range(ne):
                g = target[base + j * n + a]
                if g >= 0:
                    f[g] = acc[j]
                else:
                    shared[-1 - g] = acc[j]


@jit(types.void(i4, i4, i4, f1, f1), parallel=True)
def gather_shared(shared_dofs, ptr, position, shared, f):
    """``f[d] = sum of shared[position[q]]`` for q in ptr[j] .. ptr[j + 1], d =
    ``shared_dofs[j]``: the forces of the DOFs several elements share (twin nodes merged),
    each DOF in parallel and its elements in a fixed order."""
    for j in prange(shared_dofs.shape[0]):
        s = 0.0
        for q in range(ptr[j], ptr[j + 1]):
            s += shared[position[q]]
        f[shared_dofs[j]] = s


@jit(types.void(f1, f1, f1, f1, i1, f1, i1, f1, f1, float64, float64, float64),
     parallel=True)
def leapfrog_velocity(v, inv_m, f_int, f_int_prev, f_at, f_val, held, v_held, v_new, tau,
                      alpha, beta):
    """The velocity at the next dual instant (Eq. 9, ``p = m v``): ``m (v+ - v-) / tau =
    f_ext - f_int - f_damp`` with Rayleigh damping ``f_damp = alpha m (v+ + v-) / 2 + beta
    K v-`` (``K v- = (f_int - f_int_prev) / tau``: the stiffness part lagged by half a step,
    so no extra product). The external forces are ``f_val`` on the free DOFs ``f_at``
    (loads act on few DOFs: an edge, a point; the pass over all of them does not read a
    vector of zeros). The ``held`` DOFs then take ``v_held``."""
    a = 0.5 * alpha * tau
    c = tau / (1.0 + a)
    r = (1.0 - a) / (1.0 + a)
    if beta == 0.0:  # no stiffness damping: f_int_prev is not read
        for i in prange(v.shape[0]):
            v_new[i] = r * v[i] - c * inv_m[i] * f_int[i]
    else:
        b = beta / tau
        for i in prange(v.shape[0]):
            v_new[i] = r * v[i] - c * inv_m[i] * (f_int[i] + b * (f_int[i] - f_int_prev[i]))
    for q in range(f_at.shape[0]):
        i = f_at[q]
        v_new[i] += c * inv_m[i] * f_val[q]
    for h in held:
        v_new[h] = v_held[h]


@jit(types.UniTuple(float64, 6)(f1, f1, f1, f1, f1, f1, f1, i1, f1, f1, i1, float64,
                                 float64, float64), parallel=True)
def advance(m, u, v_old, v_new, u_new, f_int, f_int_prev, f_at, f_val, f_contact, held, tau,
            alpha, beta):
    """The next primal instant ``u_new = u + tau v_new`` (Eq. 7) and, in the same pass,
    this step's terms of the energy balance (see :mod:`decm_fast.analysis.dynamics`), with
    ``du = tau (v+ + v-) / 2`` (half of u(n+1) - u(n-1)): the kinetic energy at the new dual
    instant ``1/2 m v+^2``; the strain energy ``1/2 u+ . K u`` (the product of consecutive
    primal instants, which the leapfrog conserves exactly); and the work over ``du`` of the
    external forces (``f_val`` on the free DOFs ``f_at``) and of the contact forces
    ``f_contact`` on the free DOFs, of the Rayleigh damping forces
    there (the dissipation), and of whatever holds the ``held`` DOFs (``m (v+ - v-) / tau
    + K u`` there: supports and displacement control).
    Summed in blocks of :data:`ENERGY_BLOCK` DOFs as if every DOF were free, the blocks in
    order, then the loads' work in ``f_at`` order and the held DOFs moved from those terms
    to the supports' in their order: the same for any number of threads."""
    n = m.shape[0]
    blocks = (n + ENERGY_BLOCK - 1) // ENERGY_BLOCK
    part = np.zeros((blocks, 6))
    ha = 0.5 * alpha
    b = beta / tau
    for blk in prange(blocks):
        kin = 0.0
        strain = 0.0
        damp = 0.0
        cont = 0.0
        for i in range(blk * ENERGY_BLOCK, min(n, (blk + 1) * ENERGY_BLOCK)):
            vn = v_new[i]
            un = u[i] + tau * vn
            u_new[i] = un
            s = vn + v_old[i]
            du = 0.5 * tau * s
            kin += 0.5 * m[i] * vn * vn
            strain += 0.5 * un * f_int[i]
            fd = ha * m[i] * s
            if beta != 0.0:
                fd += b * (f_int[i] - f_int_prev[i])
            damp += fd * du
            cont += f_contact[i] * du
        part[blk, 0] = kin
        part[blk, 1] = strain
        part[blk, 4] = damp
        part[blk, 5] = cont
    out = np.zeros(6)
    for blk in range(blocks):
        for j in range(6):
            out[j] += part[blk, j]
    for q in range(f_at.shape[0]):
        i = f_at[q]
        out[2] += f_val[q] * 0.5 * tau * (v_new[i] + v_old[i])
    for i in held:
        s = v_new[i] + v_old[i]
        du = 0.5 * tau * s
        fd = ha * m[i] * s + b * (f_int[i] - f_int_prev[i])
        out[4] -= fd * du
        out[5] -= f_contact[i] * du
        out[3] += (m[i] * (v_new[i] - v_old[i]) / tau + f_int[i]) * du
    return out[0], out[1], out[2], out[3], out[4], out[5]


@jit(f1(f2, i2, f1, float64), parallel=True)
def triangle_masses(points, triangles, rho, thickness):
    """The mass of every triangle: density times area times thickness."""
    M = triangles.shape[0]
    mass = np.empty(M)
    for t in prange(M):
        i, j, k = triangles[t, 0], triangles[t, 1], triangles[t, 2]
        a = 0.5 * abs((points[j, 0] - points[i, 0]) * (points[k, 1] - points[i, 1])
                      - (points[j, 1] - points[i, 1]) * (points[k, 0] - points[i, 0]))
        mass[t] = rho[t] * a * thickness
    return mass


@jit(int64(i1, i1, i1, i1, f1, f1, f1, f1, f1, f1, f1, f1, float64, float64, int64))
def contact_passes(ga_n, gb_n, ga_t, gb_t, sign, mu, gap, inv_m, gv, P_n, P_t, active, tau,
                   tol, max_passes):
    """The contact impulses of one explicit step, pair after pair (projected Gauss-Seidel,
    serial: pairs share copies at the grid's cross points, so one fixed order): per active
    pair, the normal impulse ``P_n >= 0`` that leaves no overlap at the end of the step
    (``gap + tau sign (v_b - v_a) >= 0`` in n) and the tangential one that stops the
    slip, capped by Coulomb at ``mu P_n``. ``g*`` index the groups of copies that move as
    one (``gv`` their velocities, ``inv_m`` their inverse masses, 0 where held); the
    impulses change ``gv`` in place. Passes repeat until no impulse changes by more than
    ``tol`` (an impulse, N s); returns the passes made."""
    m = ga_n.shape[0]
    passes = 0
    while passes < max_passes:
        passes += 1
        change = 0.0
        for p in range(m):
            if active[p] == 0.0:
                continue
            a, b = ga_n[p], gb_n[p]
            w = inv_m[a] + inv_m[b]
            if w == 0.0:
                continue
            g = gap[p] + tau * sign[p] * (gv[b] - gv[a])
            new = max(0.0, P_n[p] - g / (tau * w))
            d = new - P_n[p]
            if d != 0.0:
                gv[b] += sign[p] * d * inv_m[b]
                gv[a] -= sign[p] * d * inv_m[a]
                P_n[p] = new
                change = max(change, abs(d))
            a, b = ga_t[p], gb_t[p]
            w = inv_m[a] + inv_m[b]
            if w == 0.0:
                continue
            s = gv[b] - gv[a]
            cap = mu[p] * P_n[p]
            new = min(cap, max(-cap, P_t[p] - s / w))
            d = new - P_t[p]
            if d != 0.0:
                gv[b] += d * inv_m[b]
                gv[a] -= d * inv_m[a]
                P_t[p] = new
                change = max(change, abs(d))
        if change <= tol:
            break
    return passes


@jit(types.void(f1, f1, i2, f2, i2, f3, f3, f3, f3, f3, int64))
def probe_sample(u, v, nodes, weights, dofs, B, D, out_u, out_v, out_s, k):
    """Record the probes at instant ``k``: each probe's displacement and velocity
    interpolated from its triangle's three nodes (``weights``), and the triangle's stress
    ``D B u`` (``dofs``: its six DOFs)."""
    for p in range(nodes.shape[0]):
        for c in range(2):
            su = 0.0
            sv = 0.0
            for a in range(3):
                su += weights[p, a] * u[2 * nodes[p, a] + c]
                sv += weights[p, a] * v[2 * nodes[p, a] + c]
            out_u[k, p, c] = su
            out_v[k, p, c] = sv
        e0 = 0.0
        e1 = 0.0
        e2 = 0.0
        for j in range(6):
            x = u[dofs[p, j]]
            e0 += B[p, 0, j] * x
            e1 += B[p, 1, j] * x
            e2 += B[p, 2, j] * x
        for i in range(3):
            out_s[k, p, i] = D[p, i, 0] * e0 + D[p, i, 1] * e1 + D[p, i, 2] * e2



@jit(types.UniTuple(float64, 6)(f1, f1, f1, f1, f1, f1, f1, f1, i1, f1, i1, f1, float64,
                                 float64, float64), parallel=True)
def leapfrog_advance(m, inv_m, u, v, v_new, u_new, f_int, f_int_prev, f_at, f_val, held,
                     v_held, tau, alpha, beta):
    """:func:`leapfrog_velocity` then :func:`advance` (no contact) in one pass over the DOFs,
    for a run without twin pairs, whose velocities nothing corrects between the two: the
    same formulas, each DOF's arrays read once. The pass takes every DOF as free and
    unloaded; then the loaded DOFs (``f_at``) and the ``held`` ones, few, are done again in
    their order, their first terms taken back. The sums are in fixed blocks and orders: the
    same for any number of threads."""
    n = m.shape[0]
    a = 0.5 * alpha * tau
    c = tau / (1.0 + a)
    r = (1.0 - a) / (1.0 + a)
    bt = beta / tau
    ha = 0.5 * alpha
    blocks = (n + ENERGY_BLOCK - 1) // ENERGY_BLOCK
    part = np.zeros((blocks, 3))
    for blk in prange(blocks):
        kin = 0.0
        strain = 0.0
        damp = 0.0
        for i in range(blk * ENERGY_BLOCK, min(n, (blk + 1) * ENERGY_BLOCK)):
            fi = f_int[i]
            fk = 0.0
            if beta != 0.0:
                fk = bt * (fi - f_int_prev[i])
            vo = v[i]
            vn = r * vo - c * inv_m[i] * (fi + fk)
            v_new[i] = vn
            un = u[i] + tau * vn
            u_new[i] = un
            s = vn + vo
            kin += 0.5 * m[i] * vn * vn
            strain += 0.5 * un * fi
            damp += (ha * m[i] * s + fk) * 0.5 * tau * s
        part[blk, 0] = kin
        part[blk, 1] = strain
        part[blk, 2] = damp
    kin = 0.0
    strain = 0.0
    damp = 0.0
    for blk in range(blocks):
        kin += part[blk, 0]
        strain += part[blk, 1]
        damp += part[blk, 2]
    ext = 0.0
    react = 0.0
    for q in range(f_at.shape[0] + held.shape[0]):
        loaded = q < f_at.shape[0]
        i = f_at[q] if loaded else held[q - f_at.shape[0]]
        fi = f_int[i]
        fk = bt * (fi - f_int_prev[i]) if beta != 0.0 else 0.0
        vo = v[i]
        vn = v_new[i]
        s = vn + vo
        kin -= 0.5 * m[i] * vn * vn  # the pass's terms, taken back
        strain -= 0.5 * u_new[i] * fi
        damp -= (ha * m[i] * s + fk) * 0.5 * tau * s
        vn = vn + c * inv_m[i] * f_val[q] if loaded else v_held[i]
        v_new[i] = vn
        un = u[i] + tau * vn
        u_new[i] = un
        s = vn + vo
        du = 0.5 * tau * s
        kin += 0.5 * m[i] * vn * vn
        strain += 0.5 * un * fi
        if loaded:
            damp += (ha * m[i] * s + fk) * du
            ext += f_val[q] * du
        else:
            react += (m[i] * (vn - vo) / tau + fi) * du
    return kin, strain, ext, react, damp, 0.0
