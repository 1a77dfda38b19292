"""Step 6's spatial index: the two instances of a class nearest a pose, without a full sort.

A uniform grid (about two points a cell) searched ring by ring outwards from the pose's cell.
After rings 0..r every point not yet seen is at least r cell widths away, so the search stops
as soon as the second-best distance found is below that bound; the candidates are then ordered
exactly as the full sort orders them, by (distance, POI index), so the answer, near-ties
included, is the one `sorted` over every instance gives. Small classes (the FIIR map has at
most a handful of instances) skip the grid: sorting a few points is cheaper than any index.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from sasctl.env import euclidean

# Below this many instances a plain sort is as fast as the grid and needs no build.
GRID_FROM = 64
# Rings searched before giving up on the grid (a pose far outside the points): a full scan.
MAX_RINGS = 64

Ranked = list[tuple[float, int]]


def rank_all(points: Sequence[tuple[float, float, int]], x: float, y: float) -> Ranked:
    """(distance, index) of every point, nearest first (ties by index)."""
    return sorted((euclidean(x, y, px, py), i) for px, py, i in points)


class NearestIndex:
    """The points of one class, for repeated nearest-two queries."""

    def __init__(self, points: Sequence[tuple[float, float, int]]) -> None:
        self.points = tuple(points)
        self._cells: dict[tuple[int, int], list[tuple[float, float, int]]] | None = None
        self._size = 1.0
        if len(self.points) >= GRID_FROM:
            self._grid()  # at index time, not on the first query

    def _grid(self) -> dict[tuple[int, int], list[tuple[float, float, int]]]:
        if self._cells is None:
            xs = [p[0] for p in self.points]
            ys = [p[1] for p in self.points]
            area = max((max(xs) - min(xs)) * (max(ys) - min(ys)), 1e-6)
            self._size = max(math.sqrt(2.0 * area / len(self.points)), 1e-3)
            cells: dict[tuple[int, int], list[tuple[float, float, int]]] = {}
            s = self._size
            for p in self.points:
                cells.setdefault((math.floor(p[0] / s), math.floor(p[1] / s)), []).append(p)
            self._cells = cells
        return self._cells

    def nearest_two(self, x: float, y: float) -> Ranked:
        """The first two of `rank_all` (fewer when the class has fewer points)."""
        if len(self.points) < GRID_FROM:
            return rank_all(self.points, x, y)[:2]
        cells, s = self._grid(), self._size
        cx, cy = math.floor(x / s), math.floor(y / s)
        found: Ranked = []
        for r in range(MAX_RINGS + 1):
            for key in _ring(cx, cy, r):
                for px, py, i in cells.get(key, ()):
                    found.append((euclidean(x, y, px, py), i))
            if len(found) >= 2:
                found.sort()
                del found[2:]  # only the best two can be the answer
                if found[1][0] < r * s:  # every unseen point is >= r cells away
                    return found
        return rank_all(self.points, x, y)[:2]


def _ring(cx: int, cy: int, r: int) -> list[tuple[int, int]]:
    """The cells at Chebyshev distance exactly r from (cx, cy)."""
    if r == 0:
        return [(cx, cy)]
    out = [(cx + dx, cy - r) for dx in range(-r, r + 1)]
    out += [(cx + dx, cy + r) for dx in range(-r, r + 1)]
    out += [(cx - r, cy + dy) for dy in range(-r + 1, r)]
    out += [(cx + r, cy + dy) for dy in range(-r + 1, r)]
    return out
