"""Step 6's grid gives exactly the first two of the full sort, ties and far poses included."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from sasctl.resolve.spatial import GRID_FROM, NearestIndex, rank_all


def _points(n: int, seed: int, grid: float | None) -> list[tuple[float, float, int]]:
    rng = random.Random(seed)
    pts = []
    for i in range(n):
        if grid:  # surveyed coordinates: many exact distance ties
            x, y = rng.randint(-40, 40) * grid, rng.randint(-40, 40) * grid
        else:
            x, y = rng.uniform(-100, 100), rng.uniform(-30, 30)
        pts.append((x, y, i))
    return pts


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 400),
    seed=st.integers(0, 10_000),
    grid=st.sampled_from([None, 0.05, 1.0]),
    qx=st.floats(-300, 300),
    qy=st.floats(-300, 300),
)
def test_nearest_two_is_the_sorts_first_two(
    n: int, seed: int, grid: float | None, qx: float, qy: float
) -> None:
    pts = _points(n, seed, grid)
    assert NearestIndex(pts).nearest_two(qx, qy) == rank_all(pts, qx, qy)[:2]


def test_large_class_uses_the_grid_and_far_poses_fall_back() -> None:
    pts = _points(GRID_FROM * 50, 3, None)
    idx = NearestIndex(pts)
    for q in ((0.0, 0.0), (99.0, -29.0), (1e7, -1e7)):
        assert idx.nearest_two(*q) == rank_all(pts, *q)[:2]


def test_poses_on_cell_edges_and_exact_ties_match_the_sort() -> None:
    # The stopping bound counts the pose's distance to its cell's edge: poses on grid lines
    # (edge distance 0) and surveyed points at equal distances are where it could go wrong.
    pts = _points(GRID_FROM * 8, 11, 1.0)
    idx = NearestIndex(pts)
    s = idx._size
    for k in range(-12, 13):
        for q in ((k * s, 0.0), (0.0, k * s), (k * s, k * s), (k + 0.5, -k - 0.5), (k, k)):
            assert idx.nearest_two(*q) == rank_all(pts, *q)[:2], q
