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


def tie_force_operator(n, ii, jj, rows=None, m=None):
    """The forces of the ties (on their b side; the opposite on a) from the net forces R
    they must supply, as a sparse matrix L: ``lam = L @ R``. Where a position is in one tie
    only, that tie's force is R there; ties that share positions (cross points where several
    relaxed sides meet) get the least-squares forces. It depends on the tie pattern only, so
    one pattern's forces under many loads cost a product each. ``rows``: the row of each
    tie in L (default its index), ``m`` L's rows (default the ties)."""
    rows = np.arange(len(ii)) if rows is None else rows
    m = len(ii) if m is None else m
    if not len(ii):
        return sp.csr_matrix((m, n))
    count = np.bincount(np.concatenate([ii, jj]), minlength=n)
    alone_b = count[jj] == 1
    alone_a = (count[ii] == 1) & ~alone_b
    done = alone_a | alone_b
    r = [rows[done]]
    c = [np.where(alone_b, jj, ii)[done]]
    v = [np.where(alone_b, 1.0, -1.0)[done]]
    rest = np.flatnonzero(~done)
    if len(rest):
        # the shared positions also carry the forces of the ties fixed above: a tie alone
        # at b passes R at b on to its a side (lam = R[b], and a gets -lam), one alone at a
        # passes R at a on to its b side; so R at a shared position q counts with the R of
        # every such feeder
        tr, tc, tv = shared_tie_operator(n, ii[rest], jj[rest])
        tr = rest[tr]
        fq = np.concatenate([ii[alone_b], jj[alone_a]])  # fed position
        fc = np.concatenate([jj[alone_b], ii[alone_a]])  # its feeder
        order = np.argsort(fq, kind="stable")
        fq, fc = fq[order], fc[order]
        lo, hi = np.searchsorted(fq, tc, "left"), np.searchsorted(fq, tc, "right")
        k = hi - lo
        at = np.repeat(lo, k) + (np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k))
        r += [rows[tr], rows[np.repeat(tr, k)]]
        c += [tc, fc[at]]
        v += [tv, np.repeat(tv, k)]
    return sp.csr_matrix((np.concatenate(v), (np.concatenate(r), np.concatenate(c))),
                         shape=(m, n))


def shared_tie_operator(n, ii, jj):
    """The least-squares forces of ties that share positions, ``B lam = R`` with B the
    signed incidence of ties on positions, as the entries (tie, position, value) of a
    sparse matrix. The ties fall apart into small clusters (the copies of one cross point),
    whose pseudo-inverses are computed as stacks of equal shapes."""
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
    rows, cols, vals = [], [], []
    shapes = np.unique(np.column_stack([n_pos, n_tie]), axis=0)
    for np_, nt in shapes:  # a few shapes: clusters of two to four copies
        members = np.flatnonzero((n_pos == np_) & (n_tie == nt))
        index = np.full(n_cl, -1, dtype=np.int64)
        index[members] = np.arange(len(members))
        t = np.flatnonzero(index[cl_of_tie] >= 0)
        B = np.zeros((len(members), np_, nt))
        np.add.at(B, (index[cl_of_tie[t]], local[jj[t]], tie_local[t]), 1.0)
        np.add.at(B, (index[cl_of_tie[t]], local[ii[t]], tie_local[t]), -1.0)
        p = pos[index[cl_of_pos] >= 0]
        # per cluster: its positions, and its ties, by local rank
        at = np.zeros((len(members), np_), dtype=np.int64)
        at[index[cl_of_pos[np.searchsorted(pos, p)]], local[p]] = p
        tie_at = np.zeros((len(members), nt), dtype=np.int64)
        tie_at[index[cl_of_tie[t]], tie_local[t]] = t
        X = np.linalg.pinv(B)  # (clusters, nt, np_)
        rows.append(np.repeat(tie_at[:, :, None], np_, axis=2).ravel())
        cols.append(np.repeat(at[:, None, :], nt, axis=1).ravel())
        vals.append(X.ravel())
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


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
