"""Defaults set once: `sasctl.toml`, `~/.config/sasctl/config.toml` and `SASCTL_*` variables.

Precedence is flag > environment > file > built-in default (the project file in the working
directory over the user's file). The keys are the options' parameter names; each key applies
to the commands listed for it, so `platform` sets `run`'s robot but never a stats filter. A
`[platforms.ID]` table is a platform profile (the paper's PLATFORM_PROFILES): `sasctl run
--platform ID` takes its backend, bridge URL, camera path, robot timeout and (sim) speed from it.

Cheap on purpose (every command start reads it): stat two paths, and import tomllib only when a
file exists.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sasctl.errors import ConfigError

PROJECT_FILE = "sasctl.toml"
ENV_PREFIX = "SASCTL_"
CONFIG_VAR = "SASCTL_CONFIG"  # a file to read instead of the two above; `none` reads no file

RUN = ("run",)
STATS = tuple(
    f"stats {c}"
    for c in (
        "funnel learning transfer concurrent latency fastpath tests discrepancies figures "
        "sensitivity report"
    ).split()
)


@dataclass(frozen=True, slots=True)
class Key:
    """A configurable option: its type, built-in default and the commands it applies to."""

    kind: type
    commands: tuple[str, ...]
    default: Any = None
    help: str = ""


KEYS: dict[str, Key] = {
    "env": Key(
        Path,
        (
            "env show",
            "env check",
            "env embed",
            "resolve",
            "replay",
            "run",
            "vlm prompt",
            "extract",
            "refresh",
            *STATS,
        ),
        None,
        "map directory (default: the bundled FIIR corridor)",
    ),
    "digest": Key(Path, ("resolve", "run", "vlm prompt"), None, "compiled memory digest"),
    "digest_dir": Key(
        Path, ("replay", "stats sensitivity", "stats report"), None, "directory of digests"
    ),
    "vlm": Key(
        str, RUN, "none", "L3b model: none | ollama:// or openai://HOST:PORT/MODEL | replay:FILE"
    ),
    "vlm_timeout": Key(float, ("run", "vlm check"), 120.0, "seconds to wait for one VLM reply"),
    "vlm_concurrency": Key(int, RUN, 1, "VLM calls in flight in one process"),
    "platform": Key(str, RUN, None, "the robot's platform_id"),
    "logs": Key(Path, RUN, Path("logs"), "directory `run` writes audit logs to"),
    "backend": Key(str, RUN, "sim", "sim | bridge | nav2"),
    "bridge_url": Key(str, RUN, None, "robot context server, http://HOST:8080"),
    "robot_timeout": Key(float, RUN, 5.0, "seconds to wait for the robot per request"),
    "scenarios": Key(Path, STATS, None, "scenario pattern file"),
    "jobs": Key(int, ("extract", "validate"), None, "worker processes (default: one per core)"),
    "cascade": Key(
        str,
        ("resolve", "run"),
        None,
        "paper | semantic (default: paper, or semantic with policy tunables.semantic.enabled)",
    ),
}
# A platform profile may set these (camera: the bridge's camera endpoint path).
PROFILE_KEYS: dict[str, type] = {
    "backend": str,
    "bridge_url": str,
    "camera": str,
    "robot_timeout": float,
    "speed": float,  # sim: mean driving speed in m/s (the measured xplorer-b drives ~0.27)
}


@dataclass(frozen=True, slots=True)
class Value:
    """An effective value and where it came from (`config show`)."""

    value: Any
    source: str  # "env SASCTL_VLM", "file sasctl.toml", "default"


@dataclass(frozen=True)
class Config:
    """What the files and the environment set, before the command line has its say."""

    values: dict[str, Value] = field(default_factory=dict)
    profiles: dict[str, dict[str, Value]] = field(default_factory=dict)
    files: tuple[Path, ...] = ()

    def get(self, key: str) -> Value:
        """The value of `key` from the environment or a file, else its built-in default."""
        return self.values.get(key) or Value(KEYS[key].default, "default")

    def default_map(self) -> dict[str, Any]:
        """click's `default_map`: {"run": {"vlm": ...}, "stats": {"report": {...}}, ...}."""
        tree: dict[str, Any] = {}
        for key, v in self.values.items():
            for command in KEYS[key].commands:
                node = tree
                for part in command.split():
                    node = node.setdefault(part, {})
                node[key] = str(v.value) if isinstance(v.value, Path) else v.value
        return tree

    def profile(self, platform: str) -> dict[str, Value]:
        """The `[platforms.ID]` values for one robot (empty when it has no profile)."""
        return self.profiles.get(platform, {})


def config_files(cwd: Path | None = None, environ: Mapping[str, str] | None = None) -> list[Path]:
    """The files read, lowest precedence first: the user's, then the project's."""
    environ = os.environ if environ is None else environ
    chosen = environ.get(CONFIG_VAR)
    if chosen is not None:
        return [] if chosen.lower() == "none" else [Path(chosen)]
    base = Path(environ.get("XDG_CONFIG_HOME") or Path.home() / ".config")
    found = [base / "sasctl" / "config.toml", (cwd or Path.cwd()) / PROJECT_FILE]
    return [p for p in found if p.is_file()]


def load_config(cwd: Path | None = None, environ: Mapping[str, str] | None = None) -> Config:
    """Read the config files and `SASCTL_*` variables; a bad one is a one-line ConfigError."""
    environ = os.environ if environ is None else environ
    values: dict[str, Value] = {}
    profiles: dict[str, dict[str, Value]] = {}
    files = config_files(cwd, environ)
    for path in files:
        table = _read_toml(path)
        for key, raw in table.items():
            if key == "platforms":
                _profiles(path, raw, profiles)
                continue
            if key not in KEYS:
                raise ConfigError(f"{path}: {key}: unknown key{_did_you_mean(key, KEYS)}")
            values[key] = Value(_typed(path, key, raw, KEYS[key].kind), f"file {path}")
    for key, spec in KEYS.items():
        var = ENV_PREFIX + key.upper()
        if var in environ:
            values[key] = Value(_typed(var, key, environ[var], spec.kind, env=True), f"env {var}")
    return Config(values, profiles, tuple(files))


def _read_toml(path: Path) -> dict[str, Any]:
    import tomllib

    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such config file (check {CONFIG_VAR})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc}); fix the line it names") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None


def _profiles(path: Path, raw: Any, into: dict[str, dict[str, Value]]) -> None:
    if not isinstance(raw, dict) or not all(isinstance(v, dict) for v in raw.values()):
        raise ConfigError(
            f'{path}: platforms: expected tables, e.g. [platforms.xplorer-b] backend = "bridge"'
        )
    for platform, table in raw.items():
        prof = into.setdefault(platform, {})
        for key, value in table.items():
            where = f"platforms.{platform}.{key}"
            if key not in PROFILE_KEYS:
                raise ConfigError(
                    f"{path}: {where}: unknown profile key{_did_you_mean(key, PROFILE_KEYS)} "
                    f"(a profile sets {', '.join(PROFILE_KEYS)})"
                )
            typed = _typed(path, where, value, PROFILE_KEYS[key])
            if key in ("speed", "robot_timeout") and typed <= 0:
                raise ConfigError(f"{path}: {where}: must be positive, e.g. {key} = 0.3")
            prof[key] = Value(typed, f"file {path} [platforms.{platform}]")


def _typed(where: object, key: str, raw: Any, kind: type, env: bool = False) -> Any:
    """`raw` as `kind`; environment values are strings and are converted."""
    try:
        if kind is float and (env or isinstance(raw, int | float)) and not isinstance(raw, bool):
            return float(raw)
        if kind is int and (env or isinstance(raw, int)) and not isinstance(raw, bool):
            return int(raw)
        if kind in (str, Path) and isinstance(raw, str):
            if kind is Path and not env and isinstance(where, Path):
                return where.parent / raw  # relative to the file that says it
            return kind(raw)
    except ValueError:
        pass
    noun = {float: "a number", int: "an integer", str: "a string", Path: "a path string"}[kind]
    name = str(where) if env else f"{where}: {key}"
    example = (
        f"{where}={_example(kind).strip(chr(34))}"
        if env
        else f"{key.rsplit('.', 1)[-1]} = {_example(kind)}"
    )
    return _raise(f"{name}: expected {noun}, got {raw!r}; e.g. {example}")


def _example(kind: type) -> str:
    return {float: "60.0", int: "2", str: '"…"', Path: '"path/to/it"'}[kind]


def _raise(message: str) -> Any:
    raise ConfigError(message)


def _did_you_mean(key: str, known: Mapping[str, Any]) -> str:
    import difflib

    close = difflib.get_close_matches(key, list(known), n=1)
    return f"; did you mean {close[0]}?" if close else f"; known keys: {', '.join(known)}"
