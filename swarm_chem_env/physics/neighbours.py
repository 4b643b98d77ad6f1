"""Neighbourhoods N_i = { j ≠ i : ‖q_j − q_i‖ + 1e-9 ≤ λ }, sorted by distance (spec §2.2).

A uniform cell grid of cell size λ over the swarm's bounding box makes the search O(n): each
robot scans the 3 × 3 cells around its own. Lists come back in CSR form (``start``, ``index``,
``dist``), each sorted by (distance, id) so that ties are broken deterministically.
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


@numba.njit(cache=True)
def neighbour_lists(pos, lam):
    """CSR neighbour lists: ``(start (n+1,), index (m,), dist (m,))``, each list sorted."""
    n = pos.shape[0]
    cx, cy, nx, ny, cstart, order = _grid(pos, lam)
    start = np.zeros(n + 1, np.int64)
    cap = 16 * n + 16
    index = np.empty(cap, np.int64)
    dist = np.empty(cap, np.float64)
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
                d2 = dx * dx + dy * dy
                if d2 > lam2 or j == i:
                    continue
                d = math.sqrt(d2) + 1.0e-9
                if d <= lam:
                    p = k  # insertion, key (distance, id)
                    while p > 0 and (bd[p - 1] > d or (bd[p - 1] == d and bj[p - 1] > j)):
                        bd[p] = bd[p - 1]
                        bj[p] = bj[p - 1]
                        p -= 1
                    bd[p] = d
                    bj[p] = j
                    k += 1
        if m + k > cap:
            cap = max(2 * cap, m + k)
            grown_i = np.empty(cap, np.int64)
            grown_d = np.empty(cap, np.float64)
            grown_i[:m] = index[:m]
            grown_d[:m] = dist[:m]
            index = grown_i
            dist = grown_d
        for p in range(k):
            index[m + p] = bj[p]
            dist[m + p] = bd[p]
        m += k
        start[i + 1] = m
    return start, index[:m], dist[:m]
