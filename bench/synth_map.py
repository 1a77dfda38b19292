"""A seeded synthetic fleet-sized environment: an N-node corridor grid with plants and rooms.

Nodes sit on a 1.5 m grid (a floor plan of corridors), each row a corridor joined both ways
to its neighbours, every fourth column a cross corridor; one node in ten has a room
(`room_k`) and one in five a potted plant (`plant_k`, attributes like the FIIR plants'), so a
100,000-node map has 20,000 plants for Step 6 to search. The policy is the bundled one. The
same (n, seed) gives byte-identical files.
"""

from __future__ import annotations

import math
import random
import shutil
from pathlib import Path
from typing import Any

import orjson

from sasctl.env.world import default_env_files

STEP_M = 1.5


def write_map(out: Path, n: int, seed: int = 0) -> Path:
    """Write route_graph.geojson, semantic_objects_static.geojson and policy.yaml to `out`."""
    rng = random.Random(seed)
    out.mkdir(parents=True, exist_ok=True)
    side = max(2, math.ceil(math.sqrt(n)))
    feats: list[dict[str, Any]] = []
    pois: list[dict[str, Any]] = []
    for k in range(n):
        x, y = (k % side) * STEP_M, (k // side) * STEP_M
        name = f"room_{k}" if k % 10 == 3 else f"junction_{k}"
        feats.append(_point([x, y], {"frame": "map", "id": k, "name": name}))
        if k % 5 == 1:
            attrs = {"size": rng.choice(("small", "large")), "near": rng.choice(("window", "door"))}
            px, py = x + rng.uniform(-0.5, 0.5), y + rng.uniform(-0.5, 0.5)
            pois.append(_poi(f"plant_{k}", "potted plant", k, [round(px, 2), round(py, 2)], attrs))
        elif k % 10 == 3:
            pois.append(_poi(f"lab_{k}", "laboratory", k, [x, y], {"number": f"r{k}"}))
    eid = n
    for k in range(n):
        # Corridors run along the rows; every fourth column is a cross corridor.
        for nb in (k + 1 if (k + 1) % side else None, k + side if k % 4 == 0 else None):
            if nb is not None and nb < n:
                for a, b in ((k, nb), (nb, k)):
                    feats.append(_edge(eid, a, b, side))
                    eid += 1
    graph = {"type": "FeatureCollection", "name": "synthetic", "features": feats}
    (out / "route_graph.geojson").write_bytes(orjson.dumps(graph))
    objs = {"type": "FeatureCollection", "name": "synthetic", "features": pois}
    (out / "semantic_objects_static.geojson").write_bytes(orjson.dumps(objs))
    shutil.copyfile(default_env_files().policy, out / "policy.yaml")
    return out


def _point(xy: list[float], props: dict[str, Any]) -> dict[str, Any]:
    geometry = {"type": "Point", "coordinates": xy}
    return {"type": "Feature", "geometry": geometry, "properties": props}


def _poi(
    obj_id: str, cls: str, node: int, xy: list[float], attrs: dict[str, Any]
) -> dict[str, Any]:
    props = {
        "obj_id": obj_id,
        "class_name": cls,
        "source": "synthetic",
        "nearest_node_id": node,
        "visual_signature_type": "none",
        "category": "decor" if cls == "potted plant" else "room",
        "attributes": attrs,
    }
    return _point(xy, props)


def _edge(eid: int, a: int, b: int, side: int) -> dict[str, Any]:
    pa = [(a % side) * STEP_M, (a // side) * STEP_M]
    pb = [(b % side) * STEP_M, (b // side) * STEP_M]
    return {
        "type": "Feature",
        "geometry": {"type": "MultiLineString", "coordinates": [[pa, pb]]},
        "properties": {"id": eid, "startid": a, "endid": b, "cost": 0, "overridable": True},
    }
