"""The world: route graph, static POIs, safety policy; shortest paths and distances."""

from sasctl.env.model import (
    BadPose,
    Edge,
    Node,
    Perception,
    Poi,
    Policy,
    Pose,
    Promotion,
    SemanticTunables,
    Site,
    euclidean,
)
from sasctl.env.world import EnvFiles, Environment, default_env, env_files, load_env

__all__ = [
    "BadPose",
    "Edge",
    "EnvFiles",
    "Environment",
    "Node",
    "Perception",
    "Poi",
    "Policy",
    "Pose",
    "Promotion",
    "SemanticTunables",
    "Site",
    "default_env",
    "env_files",
    "euclidean",
    "load_env",
]
