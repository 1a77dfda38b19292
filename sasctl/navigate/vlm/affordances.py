"""Build the prompt's Affordances from the world: static POIs, graph nodes, policy actions."""

from __future__ import annotations

from sasctl.env.world import Environment
from sasctl.navigate.vlm.prompt import Affordances, SceneObject


def static_objects(env: Environment) -> tuple[SceneObject, ...]:
    """The surveyed POIs as scene objects (reliable, with their signature types)."""
    return tuple(
        SceneObject(
            obj_id=p.obj_id,
            class_name=p.class_name,
            node_id=p.nearest_node_id,
            x=p.x,
            y=p.y,
            static=True,
            attributes=p.attributes,
            signature_type=p.visual_signature_type,
        )
        for p in env.pois
    )


def from_env(env: Environment, detections: tuple[SceneObject, ...] = ()) -> Affordances:
    """Affordances of an environment, plus any live detections."""
    nodes = tuple(env.nodes[i] for i in sorted(env.nodes))
    return Affordances(nodes, static_objects(env) + detections, env.policy.allowed_actions)


def neighbours(env: Environment) -> dict[int, tuple[int, ...]]:
    """Graph neighbours of every node (either edge direction), for layout/context prompts."""
    out: dict[int, set[int]] = {n: set() for n in env.nodes}
    for e in env.edges:
        out[e.start].add(e.end)
        out[e.end].add(e.start)
    return {n: tuple(sorted(s)) for n, s in out.items()}
