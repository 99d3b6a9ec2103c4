"""Ties between pair DOFs: which copies move together, and the forces the ties carry.

A closed pair ties its two copies' normal DOFs (and, while it sticks, their tangential ones):
``u[j] = u[i] + o``. Ties that share positions (cross points where several relaxed sides
meet) form small clusters.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


def bonded_groups(gm) -> np.ndarray:
    """Per node: the group of elements it belongs to, elements joined by shared nodes."""
    n_e = len(gm.local_to_global)
    nodes = np.concatenate(gm.local_to_global)
    elems = np.repeat(np.arange(n_e), [len(x) for x in gm.local_to_global])
    graph = sp.coo_matrix((np.ones(len(nodes)), (elems, n_e + nodes)),
                          shape=(n_e + gm.n_nodes, n_e + gm.n_nodes))
    _, label = connected_components(graph, directed=False)
    return label[n_e:]


def tie_forces(n, ii, jj, R):
    """Force of each tie (on its b side; the opposite on a) from the net forces R it must
    supply. Where a position is in one tie only, that tie's force is R there; ties that share
    positions (cross points where several relaxed sides meet) get the least-squares forces."""
    lam = np.zeros(len(ii))
    if not len(ii):
        return lam
    count = np.bincount(np.concatenate([ii, jj]), minlength=n)
    alone_b = count[jj] == 1
    alone_a = (count[ii] == 1) & ~alone_b
    lam[alone_b] = R[jj[alone_b]]
    lam[alone_a] = -R[ii[alone_a]]
    rest = np.flatnonzero(~(alone_a | alone_b))
    if len(rest):
        # the shared positions also carry the forces already fixed by the other ties
        done = np.flatnonzero(alone_a | alone_b)
        known = np.zeros(n)
        np.add.at(known, jj[done], lam[done])
        np.add.at(known, ii[done], -lam[done])
        lam[rest] = shared_tie_forces(n, ii[rest], jj[rest], R - known)
    return lam


def shared_tie_forces(n, ii, jj, R):
    """Least-squares forces of ties that share positions, ``B lam = R`` with B the signed
    incidence of ties on positions. The ties fall apart into small clusters (the copies of
    one cross point), solved as stacks of equal-shaped pseudo-inverses."""
    graph = sp.coo_matrix((np.ones(len(ii)), (ii, jj)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    pos = np.unique(np.concatenate([ii, jj]))
    # clusters numbered 0.., positions and ties ranked within their cluster
    cl_of_pos = np.unique(label[pos], return_inverse=True)[1].ravel()
    n_cl = int(cl_of_pos.max()) + 1
    local = np.full(n, -1, dtype=np.int64)
    local[pos] = rank_within(cl_of_pos)
    cl_of_tie = cl_of_pos[np.searchsorted(pos, ii)]
    tie_local = rank_within(cl_of_tie)
    n_pos = np.bincount(cl_of_pos, minlength=n_cl)
    n_tie = np.bincount(cl_of_tie, minlength=n_cl)
    lam = np.zeros(len(ii))
    shapes = np.unique(np.column_stack([n_pos, n_tie]), axis=0)
    for np_, nt in shapes:
        members = np.flatnonzero((n_pos == np_) & (n_tie == nt))
        index = np.full(n_cl, -1, dtype=np.int64)
        index[members] = np.arange(len(members))
        t = np.flatnonzero(index[cl_of_tie] >= 0)
        B = np.zeros((len(members), np_, nt))
        np.add.at(B, (index[cl_of_tie[t]], local[jj[t]], tie_local[t]), 1.0)
        np.add.at(B, (index[cl_of_tie[t]], local[ii[t]], tie_local[t]), -1.0)
        p = pos[index[cl_of_pos] >= 0]
        rhs = np.zeros((len(members), np_))
        rhs[index[cl_of_pos[np.searchsorted(pos, p)]], local[p]] = R[p]
        x = np.linalg.pinv(B) @ rhs[:, :, None]
        lam[t] = x[index[cl_of_tie[t]], tie_local[t], 0]
    return lam


def rank_within(group):
    """Position of each entry within its group, in the order of the entries."""
    order = np.argsort(group, kind="stable")
    start = np.concatenate([[0], np.cumsum(np.bincount(group))])
    rank = np.empty(len(group), dtype=np.int64)
    rank[order] = np.arange(len(group)) - start[group[order]]
    return rank


def tie_groups(n, ii, jj, oo):
    """Union of tied positions: u[j] = u[i] + o. Returns each position's root (the smallest
    position of its group) and its offset from the root; a redundant tie in a cycle is
    consistent or ignored."""
    graph = sp.coo_matrix((np.ones(len(ii)), (ii, jj)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    first = np.full(n, n, dtype=np.int64)
    np.minimum.at(first, label, np.arange(n))
    root = first[label]
    off = np.zeros(n)
    known = root == np.arange(n)
    # groups are small (two to four copies of a node), so a few sweeps over the ties reach
    # every position from its root
    while True:
        fwd = known[ii] & ~known[jj]
        off[jj[fwd]] = off[ii[fwd]] + oo[fwd]
        known[jj[fwd]] = True
        bwd = known[jj] & ~known[ii]
        off[ii[bwd]] = off[jj[bwd]] - oo[bwd]
        known[ii[bwd]] = True
        if not (fwd.any() or bwd.any()):
            return root, off
