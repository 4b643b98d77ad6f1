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
    index = np.empty(0, np.int64)
    dist = np.empty(0, np.float64)
    for sweep in range(2):  # sweep 0 counts, sweep 1 fills
        if sweep == 1:
            for i in range(n):
                start[i + 1] += start[i]
            m = start[n]
            index = np.empty(m, np.int64)
            dist = np.empty(m, np.float64)
        for i in range(n):
            k = 0
            base = start[i]
            for gx in range(max(cx[i] - 1, 0), min(cx[i] + 2, nx)):
                for gy in range(max(cy[i] - 1, 0), min(cy[i] + 2, ny)):
                    c = gx * ny + gy
                    for s in range(cstart[c], cstart[c + 1]):
                        j = order[s]
                        if j == i:
                            continue
                        dx = pos[j, 0] - pos[i, 0]
                        dy = pos[j, 1] - pos[i, 1]
                        d = math.sqrt(dx * dx + dy * dy) + 1.0e-9
                        if d <= lam:
                            if sweep == 0:
                                start[i + 1] += 1
                            else:
                                # insertion into the sorted list, key (distance, id)
                                p = base + k
                                while p > base and (dist[p - 1] > d or (
                                        dist[p - 1] == d and index[p - 1] > j)):
                                    dist[p] = dist[p - 1]
                                    index[p] = index[p - 1]
                                    p -= 1
                                dist[p] = d
                                index[p] = j
                            k += 1
    return start, index, dist
