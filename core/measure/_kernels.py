"""numba kernel of the weighting function. Arrays and scalars only; called
through :mod:`core.measure.weight`, which validates the inputs and holds the
plain-numpy twin."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


#: scratch cell layout (uint16): bit 0 = observed, bits 1-5 = owning part, bits 6-15 = particle mark
MAX_PARTS = 31
MAX_MARK = 1023


@njit(parallel=True, cache=True, nogil=True)
def count_batch(
    T, points, offsets, occ, shape, scratch, marks, origin, inv_voxel, hits_first, hits_any, model, overlap
):
    """Per particle and part: counts of the posed model's points against the grid.

    T (N, S, 4, 4) segment world transforms; points (P, 3) float32 in segment
    frames, grouped by segment (offsets (S + 1,)); occ (X·Y·Z,) uint8, the
    observation flattened in C order, shape (X, Y, Z), voxel (0, 0, 0) centred
    on origin. scratch (W, X·Y·Z) uint16 holds one copy of the observation per
    worker (bit 0), on which each particle marks the cells it visits with its
    mark and the visiting part, so the grids are never cleared between
    particles. marks (W,) int64 is each worker's last mark (0: grid not loaded
    yet); after MAX_MARK particles the worker reloads its grid from occ.

    Each part is done in two passes: first every point's cell index (-1
    outside the grid), a branch-free loop the compiler vectorises; then the
    gather/scatter over the cells. That is 1.6x faster than one fused loop.

    Writes (N, S) int32 arrays:
      hits_first  observed voxels first claimed by the part (in segment order)
      hits_any    points of the part on observed voxels (no claiming)
      model       voxels first visited by the part, plus its points outside the grid
      overlap     points landing on a voxel another part visited first
    """
    N = T.shape[0]
    S = offsets.shape[0] - 1
    W = scratch.shape[0]
    X, Y, Z = shape[0], shape[1], shape[2]
    YZ = Y * Z
    P = points.shape[0]
    px = points[:, 0].copy()
    py = points[:, 1].copy()
    pz = points[:, 2].copy()
    for w in prange(W):
        grid = scratch[w]
        cells = np.empty(P, np.int64)
        for n in range(w, N, W):
            mark = marks[w] + 1
            if mark > MAX_MARK or marks[w] == 0:
                for c in range(grid.shape[0]):
                    grid[c] = occ[c]
                mark = 1
            marks[w] = mark
            for s in range(S):
                # world -> voxel: idx = (R p + t - origin) / v, rounded to the nearest centre
                r00 = T[n, s, 0, 0] * inv_voxel
                r01 = T[n, s, 0, 1] * inv_voxel
                r02 = T[n, s, 0, 2] * inv_voxel
                r10 = T[n, s, 1, 0] * inv_voxel
                r11 = T[n, s, 1, 1] * inv_voxel
                r12 = T[n, s, 1, 2] * inv_voxel
                r20 = T[n, s, 2, 0] * inv_voxel
                r21 = T[n, s, 2, 1] * inv_voxel
                r22 = T[n, s, 2, 2] * inv_voxel
                t0 = (T[n, s, 0, 3] - origin[0]) * inv_voxel + 0.5
                t1 = (T[n, s, 1, 3] - origin[1]) * inv_voxel + 0.5
                t2 = (T[n, s, 2, 3] - origin[2]) * inv_voxel + 0.5
                a = offsets[s]
                b = offsets[s + 1]
                for p in range(a, b):
                    fi = r00 * px[p] + r01 * py[p] + r02 * pz[p] + t0
                    fj = r10 * px[p] + r11 * py[p] + r12 * pz[p] + t1
                    fk = r20 * px[p] + r21 * py[p] + r22 * pz[p] + t2
                    ok = (fi >= 0.0) & (fj >= 0.0) & (fk >= 0.0) & (fi < X) & (fj < Y) & (fk < Z)
                    c = np.int64(fi) * YZ + np.int64(fj) * Z + np.int64(fk)
                    cells[p] = c if ok else -1
                tag = np.uint16((mark << 6) | (s << 1))
                hf = 0
                ha = 0
                md = 0
                ov = 0
                for p in range(a, b):
                    c = cells[p]
                    if c < 0:
                        md += 1
                        continue
                    cell = grid[c]
                    o = cell & 1
                    ha += o
                    if (cell >> 6) != mark:
                        grid[c] = tag | o
                        md += 1
                        hf += o
                    elif ((cell >> 1) & 31) != s:
                        ov += 1
                hits_first[n, s] = hf
                hits_any[n, s] = ha
                model[n, s] = md
                overlap[n, s] = ov


@njit(cache=True, nogil=True)
def fixed_cells(T, points, offsets, moving, occ, shape, origin, inv_voxel, owner, hits_first, hits_any, model, overlap):
    """The parts that hold still, counted once: their cells and counts among themselves.

    T (S, 4, 4) the base pose's segment transforms; moving (S,) bool, the parts
    left out. owner (X·Y·Z,) int32, all -1 on entry, receives per cell the
    first fixed part visiting it and how many of that part's points land there,
    ``(part << 16) | points`` (a part has fewer than 65,536 points on one voxel).
    Writes (S,) int32 counts of the fixed parts as :func:`count_batch` would
    give them without the moving parts (zero for the moving ones). The
    transform and rounding are those of :func:`count_batch`, so every point
    lands in the same cell.
    """
    S = offsets.shape[0] - 1
    X, Y, Z = shape[0], shape[1], shape[2]
    YZ = Y * Z
    P = points.shape[0]
    px = points[:, 0].copy()
    py = points[:, 1].copy()
    pz = points[:, 2].copy()
    cells = np.empty(P, np.int64)
    for s in range(S):
        hits_first[s] = 0
        hits_any[s] = 0
        model[s] = 0
        overlap[s] = 0
        if moving[s]:
            continue
        r00 = T[s, 0, 0] * inv_voxel
        r01 = T[s, 0, 1] * inv_voxel
        r02 = T[s, 0, 2] * inv_voxel
        r10 = T[s, 1, 0] * inv_voxel
        r11 = T[s, 1, 1] * inv_voxel
        r12 = T[s, 1, 2] * inv_voxel
        r20 = T[s, 2, 0] * inv_voxel
        r21 = T[s, 2, 1] * inv_voxel
        r22 = T[s, 2, 2] * inv_voxel
        t0 = (T[s, 0, 3] - origin[0]) * inv_voxel + 0.5
        t1 = (T[s, 1, 3] - origin[1]) * inv_voxel + 0.5
        t2 = (T[s, 2, 3] - origin[2]) * inv_voxel + 0.5
        a = offsets[s]
        b = offsets[s + 1]
        for p in range(a, b):
            fi = r00 * px[p] + r01 * py[p] + r02 * pz[p] + t0
            fj = r10 * px[p] + r11 * py[p] + r12 * pz[p] + t1
            fk = r20 * px[p] + r21 * py[p] + r22 * pz[p] + t2
            ok = (fi >= 0.0) & (fj >= 0.0) & (fk >= 0.0) & (fi < X) & (fj < Y) & (fk < Z)
            c = np.int64(fi) * YZ + np.int64(fj) * Z + np.int64(fk)
            cells[p] = c if ok else -1
        hf = 0
        ha = 0
        md = 0
        ov = 0
        for p in range(a, b):
            c = cells[p]
            if c < 0:
                md += 1
                continue
            o = np.int64(occ[c] != 0)
            ha += o
            f = owner[c]
            if f < 0:
                owner[c] = (s << 16) | 1
                md += 1
                hf += o
            elif (f >> 16) != s:
                ov += 1
            else:
                owner[c] = f + 1
        hits_first[s] = hf
        hits_any[s] = ha
        model[s] = md
        overlap[s] = ov


@njit(parallel=True, cache=True, nogil=True)
def count_moving(
    T,
    points,
    offsets,
    moving,
    occ,
    shape,
    scratch,
    marks,
    origin,
    inv_voxel,
    owner,
    base_hits_first,
    base_hits_any,
    base_model,
    base_overlap,
    hits_first,
    hits_any,
    model,
    overlap,
):
    """:func:`count_batch` for particles that differ only in some parts: the others' cells are known.

    moving (K,) int64, the moving segments in segment order; only their
    transforms in T (N, S, 4, 4) are read. owner and the base counts (S,) come
    from :func:`fixed_cells` for the parts that hold still. Per particle, only
    the moving parts' points are walked; where a moving part lands on a cell a
    fixed part visits, the claim goes to whichever comes first in segment order:
    a moving part before the fixed owner takes the cell from it (the owner
    loses the voxel and its points there become overlap), one after it finds
    the cell taken. The counts are those of :func:`count_batch`, exactly.
    """
    N = T.shape[0]
    S = offsets.shape[0] - 1
    K = moving.shape[0]
    W = scratch.shape[0]
    X, Y, Z = shape[0], shape[1], shape[2]
    YZ = Y * Z
    P = points.shape[0]
    px = points[:, 0].copy()
    py = points[:, 1].copy()
    pz = points[:, 2].copy()
    for w in prange(W):
        grid = scratch[w]
        cells = np.empty(P, np.int64)
        for n in range(w, N, W):
            mark = marks[w] + 1
            if mark > MAX_MARK or marks[w] == 0:
                for c in range(grid.shape[0]):
                    grid[c] = occ[c]
                mark = 1
            marks[w] = mark
            for s in range(S):
                hits_first[n, s] = base_hits_first[s]
                hits_any[n, s] = base_hits_any[s]
                model[n, s] = base_model[s]
                overlap[n, s] = base_overlap[s]
            for k in range(K):
                s = moving[k]
                r00 = T[n, s, 0, 0] * inv_voxel
                r01 = T[n, s, 0, 1] * inv_voxel
                r02 = T[n, s, 0, 2] * inv_voxel
                r10 = T[n, s, 1, 0] * inv_voxel
                r11 = T[n, s, 1, 1] * inv_voxel
                r12 = T[n, s, 1, 2] * inv_voxel
                r20 = T[n, s, 2, 0] * inv_voxel
                r21 = T[n, s, 2, 1] * inv_voxel
                r22 = T[n, s, 2, 2] * inv_voxel
                t0 = (T[n, s, 0, 3] - origin[0]) * inv_voxel + 0.5
                t1 = (T[n, s, 1, 3] - origin[1]) * inv_voxel + 0.5
                t2 = (T[n, s, 2, 3] - origin[2]) * inv_voxel + 0.5
                a = offsets[s]
                b = offsets[s + 1]
                for p in range(a, b):
                    fi = r00 * px[p] + r01 * py[p] + r02 * pz[p] + t0
                    fj = r10 * px[p] + r11 * py[p] + r12 * pz[p] + t1
                    fk = r20 * px[p] + r21 * py[p] + r22 * pz[p] + t2
                    ok = (fi >= 0.0) & (fj >= 0.0) & (fk >= 0.0) & (fi < X) & (fj < Y) & (fk < Z)
                    c = np.int64(fi) * YZ + np.int64(fj) * Z + np.int64(fk)
                    cells[p] = c if ok else -1
                tag = np.uint16((mark << 6) | (s << 1))
                hf = 0
                ha = 0
                md = 0
                ov = 0
                for p in range(a, b):
                    c = cells[p]
                    if c < 0:
                        md += 1
                        continue
                    cell = grid[c]
                    o = cell & 1
                    ha += o
                    f = owner[c]
                    if (cell >> 6) != mark:  # the first moving part on this cell
                        grid[c] = tag | o
                        if f < 0:
                            md += 1
                            hf += o
                        elif (f >> 16) > s:  # it comes before the fixed owner: the cell is its
                            fs = f >> 16
                            md += 1
                            hf += o
                            model[n, fs] -= 1
                            hits_first[n, fs] -= o
                            overlap[n, fs] += f & 0xFFFF
                        else:
                            ov += 1
                    elif ((cell >> 1) & 31) != s or (f >= 0 and (f >> 16) < s):
                        ov += 1
                hits_first[n, s] = hf
                hits_any[n, s] = ha
                model[n, s] = md
                overlap[n, s] = ov


@njit(cache=True, nogil=True)
def dice(hits, model, sel, whole, n_occupied, out):
    """The Dice form of :func:`core.measure.weight.combine` per particle, into ``out (N,)``.

    hits, model (N, S) int32 counts; sel (S,) bool, the parts weighed. ``whole``: every part weighed,
    ``2 h / (model + occupied)``; otherwise the observed voxels the other parts claim are left out of
    the occupied ones. Integer sums, so the weights are those of the numpy expression bit for bit.
    """
    N, S = hits.shape
    for n in range(N):
        h = 0
        m = 0
        elsewhere = 0
        for s in range(S):
            if sel[s]:
                h += hits[n, s]
                m += model[n, s]
            else:
                elsewhere += hits[n, s]
        denom = m + n_occupied if whole else m + max(n_occupied - elsewhere, 0)
        w = 2.0 * h / denom if denom > 0 else 0.0
        out[n] = 0.0 if w < 0.0 else (1.0 if w > 1.0 else w)
