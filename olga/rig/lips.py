"""The lip contours: the upper and the lower lip's edge along the mouth (global vertex ids,
right to left), their pairing, and the face graph tied across separate lip parts.  What stage 2
of the rigger (the lip line) and stage 5 (weights) stand on; docs/rigging.md."""

from __future__ import annotations

import numpy as np

from olga.rig.model import RigError
from olga.rig.surface import SurfaceGraph


def pairs(v, upper_chain, lower_chain, count: int) -> np.ndarray:
    """``(k, 2)`` (upper, lower) vertex pairs along the mouth: for the cut surface every vertex of
    the line with its copy, else ``count`` positions from corner to corner."""
    upper_chain = np.asarray(upper_chain)
    lower_chain = np.asarray(lower_chain)
    if len(upper_chain) == len(lower_chain) and np.allclose(
            v[upper_chain], v[lower_chain], atol=1e-6):
        return np.stack([upper_chain, lower_chain], 1)
    x0 = max(v[upper_chain, 0].min(), v[lower_chain, 0].min())
    x1 = min(v[upper_chain, 0].max(), v[lower_chain, 0].max())
    xs = np.linspace(x0, x1, count)
    out = []
    for x in xs:
        out.append((int(upper_chain[np.argmin(np.abs(v[upper_chain, 0] - x))]),
                    int(lower_chain[np.argmin(np.abs(v[lower_chain, 0] - x))])))
    return np.array(out, np.int64)


def contours(model, v, f, lip_parts, P, wh, ycurve):
    """Upper and lower lip contours (global vertex ids, right to left) of lips apart at rest:
    separate lip parts (their edges facing each other) or an opening in the surface (its
    boundary loop, split at the corners)."""
    off = model.offsets()
    cr, cl = P["mouth_corner_right"], P["mouth_corner_left"]
    xs = np.linspace(cr[0], cl[0], 25)
    if lip_parts:
        chains = []
        for nm, upper in zip(lip_parts, (True, False), strict=True):
            ids = model.block(nm)
            pv = v[ids]
            chain = []
            for x in xs:
                near = np.abs(pv[:, 0] - x) < 0.06 * wh + 1e-9
                if not near.any():
                    near = np.abs(pv[:, 0] - x) <= np.abs(pv[:, 0] - x).min() + 1e-9
                cand = np.flatnonzero(near)
                y = pv[cand, 1]
                score = -y if upper else y
                best = cand[score >= score.max() - 0.02 * wh]
                chain.append(int(ids[best[np.argmax(pv[best, 2])]]))
            chains.append(np.array(list(dict.fromkeys(chain))))
        return chains[0], chains[1]
    # an opening: boundary edges near the mouth
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    es = np.sort(e, axis=1)
    uniq, counts = np.unique(es, axis=0, return_counts=True)
    bnd = uniq[counts == 1]
    centre = 0.5 * (P["upper_lip_center"] + P["lower_lip_center"])
    near = np.linalg.norm(v[bnd].mean(axis=1) - centre, axis=1) < 1.6 * wh
    bnd = bnd[near]
    if not len(bnd):
        raise RigError("no surface between the lips and no opening at the mouth: check the "
                       "lip landmarks (upper_lip_center, lower_lip_center)")
    # the loop (or loops, at a pinched boundary) of the opening itself: the boundary pieces
    # that hold the edge points nearest to the two lip centres
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    nb = len(v)
    lab = connected_components(coo_matrix((np.ones(len(bnd)), (bnd[:, 0], bnd[:, 1])),
                                          shape=(nb, nb)), directed=False)[1]
    ends = np.unique(bnd)
    keep = {int(lab[ends[np.argmin(np.linalg.norm(v[ends] - P[k], axis=1))]])
            for k in ("upper_lip_center", "lower_lip_center")}
    bnd = bnd[np.isin(lab[bnd[:, 0]], list(keep))]
    loop_v = np.unique(bnd)
    del off
    right = int(loop_v[np.argmin(np.linalg.norm(v[loop_v] - cr, axis=1))])
    left = int(loop_v[np.argmin(np.linalg.norm(v[loop_v] - cl, axis=1))])
    # the edge of the opening above the lip line is the upper lip's, below it the lower's
    inner = loop_v[(loop_v != right) & (loop_v != left)
                   & (v[loop_v, 0] > v[right, 0]) & (v[loop_v, 0] < v[left, 0])]
    above = v[inner, 1] >= ycurve(v[inner, 0])
    chains = []
    for sel in (above, ~above):
        part = inner[sel]
        part = part[np.argsort(v[part, 0])]
        chains.append(np.concatenate([[right], part, [left]]).astype(np.int64))
    if min(len(c) for c in chains) < 3:
        raise RigError("the opening at the mouth has no upper or no lower edge between the "
                       "mouth corners: check the corner landmarks")
    return chains[0], chains[1]


def link_lips(v, ff, face_ids, lip_parts, model, ycurve, wh):
    """The face graph with each lip part tied to the skin on its own side of the lip line (never
    across it: the upper lip's edge lies closer to the lower skin than its own skin does)."""
    from scipy.spatial import cKDTree

    g = SurfaceGraph(v, ff, allowed=face_ids)
    lip_ids = np.concatenate([model.block(nm) for nm in lip_parts])
    others = np.setdiff1d(face_ids, lip_ids)
    tree = cKDTree(v[others])
    rows, cols, data = [], [], []
    for nm, sign in zip(lip_parts, (1.0, -1.0), strict=True):
        ids = model.block(nm)
        side_o = np.sign(v[others, 1] - ycurve(v[others, 0])) == sign
        sub = others[side_o]
        if not len(sub):
            continue
        t2 = cKDTree(v[sub])
        d, k = t2.query(v[ids])
        lim = np.quantile(d, 0.35)
        sel = d <= lim
        rows += ids[sel].tolist()
        cols += sub[k[sel]].tolist()
        data += (d[sel] + 1e-6).tolist()
    del tree
    from scipy.sparse import csr_matrix

    extra = csr_matrix((data + data, (rows + cols, cols + rows)), shape=g.matrix.shape)
    g.matrix = (g.matrix + extra).tocsr()
    return g
