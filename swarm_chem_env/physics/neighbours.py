"""Neighbourhoods N_i = { j ≠ i : ‖q_j − q_i‖ + 1e-9 ≤ λ }, sorted by distance (spec §2.2).

A uniform cell grid of cell size λ over the swarm's bounding box makes the search O(n): each
robot scans the 3 × 3 cells around its own (3-D positions: the 3 × 3 × 3 cells). Lists come back
in CSR form (``start``, ``index``, ``dist``), each sorted by (distance, id) so that ties are
broken deterministically; the lists do not depend on the grid (only its speed does).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["neighbour_lists"]


@numba.njit(cache=True)
def _grid(pos, lam):
    n = pos.shape[0]
    xmin, ymin = pos[0, 0], pos[0, 1]
    xmax, ymax = xmin, ymin
    for i in range(1, n):
        xmin = min(xmin, pos[i, 0])
        xmax = max(xmax, pos[i, 0])
        ymin = min(ymin, pos[i, 1])
        ymax = max(ymax, pos[i, 1])
    # Cap the grid size so a stray robot far away cannot blow up memory (cells then grow).
    cell = lam
    span = max(xmax - xmin, ymax - ymin)
    limit = 4.0 * math.sqrt(n) + 4.0
    if span / cell > limit:
        cell = span / limit
    nx = int((xmax - xmin) / cell) + 1
    ny = int((ymax - ymin) / cell) + 1
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    counts = np.zeros(nx * ny + 1, np.int64)
    for i in range(n):
        cx[i] = min(int((pos[i, 0] - xmin) / cell), nx - 1)
        cy[i] = min(int((pos[i, 1] - ymin) / cell), ny - 1)
        counts[cx[i] * ny + cy[i] + 1] += 1
    for c in range(nx * ny):
        counts[c + 1] += counts[c]
    order = np.empty(n, np.int64)
    fill = counts[:-1].copy()
    for i in range(n):  # ids stay ascending inside a cell
        c = cx[i] * ny + cy[i]
        order[fill[c]] = i
        fill[c] += 1
    return cx, cy, nx, ny, counts, order


@numba.njit(cache=True, inline="always")
def _insert(bj, bd, k, j, d):
    """Insert neighbour j at distance d into the sorted list bj/bd[:k] (key (distance, id));
    returns the new length."""
    p = k
    while p > 0 and (bd[p - 1] > d or (bd[p - 1] == d and bj[p - 1] > j)):
        bd[p] = bd[p - 1]
        bj[p] = bj[p - 1]
        p -= 1
    bd[p] = d
    bj[p] = j
    return k + 1


@numba.njit(cache=True, inline="always")
def _consider(d2, i, j, lam, lam2, bj, bd, k):
    """Robot j at squared distance ``d2`` from robot i: into i's list bj/bd[:k] if it is
    another robot within λ (‖·‖ + 1e-9 ≤ λ; ``lam2`` the loose squared pre-test); returns the
    list's length."""
    if d2 > lam2 or j == i:
        return k
    d = math.sqrt(d2) + 1.0e-9
    return _insert(bj, bd, k, j, d) if d <= lam else k


@numba.njit(cache=True, inline="always")
def _append(index, dist, m, bj, bd, k):
    """Append one robot's list bj/bd[:k] to the CSR arrays (grown when full)."""
    if m + k > index.shape[0]:
        cap = max(2 * index.shape[0], m + k)
        grown_i = np.empty(cap, np.int64)
        grown_d = np.empty(cap, np.float64)
        grown_i[:m] = index[:m]
        grown_d[:m] = dist[:m]
        index = grown_i
        dist = grown_d
    for p in range(k):
        index[m + p] = bj[p]
        dist[m + p] = bd[p]
    return index, dist, m + k


@numba.njit(cache=True)
def _grid3(pos, lam):
    """:func:`_grid` of 3-D positions: cells (cx, cy, cz), cell c = (cx·ny + cy)·nz + cz."""
    n = pos.shape[0]
    lo = pos[0].copy()
    hi = pos[0].copy()
    for i in range(1, n):
        for a in range(3):
            lo[a] = min(lo[a], pos[i, a])
            hi[a] = max(hi[a], pos[i, a])
    cell = lam
    span = max(hi[0] - lo[0], max(hi[1] - lo[1], hi[2] - lo[2]))
    limit = 4.0 * n ** (1.0 / 3.0) + 4.0  # cap the cells per axis (cell ≥ λ either way)
    if span / cell > limit:
        cell = span / limit
    nc = np.empty(3, np.int64)
    for a in range(3):
        nc[a] = int((hi[a] - lo[a]) / cell) + 1
    ny, nz = nc[1], nc[2]
    cid = np.empty((n, 3), np.int64)
    counts = np.zeros(nc[0] * ny * nz + 1, np.int64)
    for i in range(n):
        for a in range(3):
            cid[i, a] = min(int((pos[i, a] - lo[a]) / cell), nc[a] - 1)
        counts[(cid[i, 0] * ny + cid[i, 1]) * nz + cid[i, 2] + 1] += 1
    for c in range(nc[0] * ny * nz):
        counts[c + 1] += counts[c]
    order = np.empty(n, np.int64)
    fill = counts[:-1].copy()
    for i in range(n):  # ids stay ascending inside a cell
        c = (cid[i, 0] * ny + cid[i, 1]) * nz + cid[i, 2]
        order[fill[c]] = i
        fill[c] += 1
    return cid, nc, counts, order


@numba.njit(cache=True)
def _lists3(pos, lam):
    """:func:`neighbour_lists` of 3-D positions (the 3 × 3 × 3 cells around each robot)."""
    n = pos.shape[0]
    cid, nc, cstart, order = _grid3(pos, lam)
    ny, nz = nc[1], nc[2]
    start = np.zeros(n + 1, np.int64)
    index = np.empty(16 * n + 16, np.int64)
    dist = np.empty(16 * n + 16, np.float64)
    lam2 = lam * lam * (1.0 + 1.0e-9)
    bj = np.empty(n, np.int64)
    bd = np.empty(n, np.float64)
    m = 0
    for i in range(n):
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        k = 0
        gzlo = max(cid[i, 2] - 1, 0)
        gzhi = min(cid[i, 2] + 2, nz)
        for gx in range(max(cid[i, 0] - 1, 0), min(cid[i, 0] + 2, nc[0])):
            for gy in range(max(cid[i, 1] - 1, 0), min(cid[i, 1] + 2, ny)):
                c0 = (gx * ny + gy) * nz
                for s in range(cstart[c0 + gzlo], cstart[c0 + gzhi]):
                    j = order[s]
                    dx = pos[j, 0] - xi
                    dy = pos[j, 1] - yi
                    dz = pos[j, 2] - zi
                    k = _consider(dx * dx + dy * dy + dz * dz, i, j, lam, lam2, bj, bd, k)
        index, dist, m = _append(index, dist, m, bj, bd, k)
        start[i + 1] = m
    return start, index[:m], dist[:m]


@numba.njit(cache=True)
def neighbour_lists(pos, lam):
    """CSR neighbour lists: ``(start (n+1,), index (m,), dist (m,))``, each list sorted;
    ``pos`` (n, 2) or (n, 3)."""
    if pos.shape[1] == 3:
        return _lists3(pos, lam)
    n = pos.shape[0]
    cx, cy, nx, ny, cstart, order = _grid(pos, lam)
    start = np.zeros(n + 1, np.int64)
    index = np.empty(16 * n + 16, np.int64)
    dist = np.empty(16 * n + 16, np.float64)
    # cheap squared-distance pre-test; the exact test below decides (the bound is loose enough
    # that no pair with sqrt(d2) + 1e-9 <= lam is skipped by rounding)
    lam2 = lam * lam * (1.0 + 1.0e-9)
    bj = np.empty(n, np.int64)  # robot i's list, kept sorted by (distance, id)
    bd = np.empty(n, np.float64)
    m = 0
    for i in range(n):
        xi = pos[i, 0]
        yi = pos[i, 1]
        k = 0
        gylo = max(cy[i] - 1, 0)
        gyhi = min(cy[i] + 2, ny)
        for gx in range(max(cx[i] - 1, 0), min(cx[i] + 2, nx)):
            # cells (gx, gylo..gyhi-1) are consecutive in the cell order: one range
            for s in range(cstart[gx * ny + gylo], cstart[gx * ny + gyhi]):
                j = order[s]
                dx = pos[j, 0] - xi
                dy = pos[j, 1] - yi
                k = _consider(dx * dx + dy * dy, i, j, lam, lam2, bj, bd, k)
        index, dist, m = _append(index, dist, m, bj, bd, k)
        start[i + 1] = m
    return start, index[:m], dist[:m]
