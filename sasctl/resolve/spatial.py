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
from functools import cache

from sasctl.env import euclidean

# Below this many instances a plain sort is as fast as the grid and needs no build.
GRID_FROM = 64
# Rings searched before giving up on the grid (a pose far outside the points): a full scan.
MAX_RINGS = 64

Ranked = list[tuple[float, int]]


def rank_all(points: Sequence[tuple[float, float, int]], x: float, y: float) -> Ranked:
    """(distance, index) of every point, nearest first (ties by index)."""
    return sorted((euclidean(x, y, px, py), i) for px, py, i in points)


# Cells are keyed by one int, cx * _STRIDE + cy (hashing an int is cheaper than a pair): with
# coordinates within ±1e6 m and cells of at least 1e-3 m, |cy| < 2^31, so keys are distinct.
_STRIDE = 1 << 32
# Relative slack on the stopping bound, for the rounding of x / size against the cell edges.
_SLACK = 1e-9


class NearestIndex:
    """The points of one class, for repeated nearest-two queries."""

    def __init__(self, points: Sequence[tuple[float, float, int]]) -> None:
        self.points = tuple(points)
        self._cells: dict[int, list[tuple[float, float, int]]] | None = None
        self._size = 1.0
        if len(self.points) >= GRID_FROM:
            self._grid()  # at index time, not on the first query

    def _grid(self) -> dict[int, list[tuple[float, float, int]]]:
        if self._cells is None:
            xs = [p[0] for p in self.points]
            ys = [p[1] for p in self.points]
            area = max((max(xs) - min(xs)) * (max(ys) - min(ys)), 1e-6)
            self._size = max(math.sqrt(2.0 * area / len(self.points)), 1e-3)
            cells: dict[int, list[tuple[float, float, int]]] = {}
            s = self._size
            # Fresh floats (x * 1.0 is x, sign included, in a new object), allocated together:
            # a POI's own coordinates lie scattered among the parsed map's objects, and a
            # query reads some 20 of them; on a 100,000-node map, cache misses tripled its time.
            for px, py, i in self.points:
                key = math.floor(px / s) * _STRIDE + math.floor(py / s)
                cells.setdefault(key, []).append((px * 1.0, py * 1.0, i))
            self._cells = cells
        return self._cells

    def nearest_two(self, x: float, y: float) -> Ranked:
        """The first two of `rank_all` (fewer when the class has fewer points)."""
        if len(self.points) < GRID_FROM:
            return rank_all(self.points, x, y)[:2]
        get, s, hypot = self._grid().get, self._size, math.hypot
        fx, fy = x / s, y / s
        cx, cy = math.floor(fx), math.floor(fy)
        # How far the pose is from its own cell's nearest side, in cells: every point outside
        # rings 0..r is at least (r + edge) cells away, not only r.
        edge = min(fx - cx, cx + 1 - fx, fy - cy, cy + 1 - fy)
        inf = (math.inf, -1)
        best, second = inf, inf
        for r in range(MAX_RINGS + 1):
            for dx, dy in _ring(r):
                for px, py, i in get((cx + dx) * _STRIDE + cy + dy, ()):
                    d = (hypot(x - px, y - py), i)  # = euclidean(x, y, px, py), inlined
                    if d < second:
                        best, second = (d, best) if d < best else (best, d)
            if second[0] < (r + edge) * s * (1.0 - _SLACK):
                return [best, second]
        return rank_all(self.points, x, y)[:2]


@cache
def _ring(r: int) -> tuple[tuple[int, int], ...]:
    """The cell offsets at Chebyshev distance exactly r."""
    if r == 0:
        return ((0, 0),)
    out = [(dx, -r) for dx in range(-r, r + 1)]
    out += [(dx, r) for dx in range(-r, r + 1)]
    out += [(-r, dy) for dy in range(-r + 1, r)]
    out += [(r, dy) for dy in range(-r + 1, r)]
    return tuple(out)
