"""The controlled scenarios of §6.4: load the pattern file, classify instructions, mark correctness.

The patterns live in `scenarios.json` (package data) so a reader can replace them with
`--scenarios FILE` without touching code; the protocol selections (which session and platform
each table of the paper is computed on) and the funnel's row labels live there too.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import orjson
import polars as pl

from sasctl.audit.record import FAST_PATH_METHODS as FAST_PATH
from sasctl.env import Environment
from sasctl.errors import UsageError, located
from sasctl.extract.frame import collect_one
from sasctl.text import normalize

FAST_PATH_METHODS = tuple(m.value for m in FAST_PATH)


def fast_path_expr() -> pl.Expr:
    """True for a decision completed on the fast path: an L3a method the validator allowed."""
    # "go to node 99" is logged as L3a_deterministic but blocked (node_exists): it never ran, so
    # it is no fast-path answer. A record without a validation object (null) keeps its method.
    fast = pl.col("resolution_method").is_in(FAST_PATH_METHODS).fill_null(False)
    return fast & pl.col("allowed").fill_null(True)


def is_fast_path(method: str | None, allowed: bool | None) -> bool:
    """`fast_path_expr` for one decision (the live monitor counts as it reads)."""
    return method in FAST_PATH_METHODS and allowed is not False


PROTOCOL_TABLES = ("learning", "transfer", "concurrent")


@dataclass(frozen=True, slots=True)
class Scenario:
    """One controlled scenario: a pattern on the normalised instruction and its expected target."""

    id: str
    label: str
    category: str
    pattern: re.Pattern[str]
    expected_method: str
    expected_node: int | None = None
    # S5 has no fixed target: the correct node is the nearest POI of this class to the start pose.
    expected_nearest_class: str | None = None


@dataclass(frozen=True, slots=True)
class ScenarioSet:
    """The scenario patterns, the paper's protocol selections and the funnel labels."""

    source: str
    scenarios: tuple[Scenario, ...]
    protocol: dict[str, dict[str, str]] = field(hash=False, compare=False)
    funnel_labels: dict[str, str] = field(hash=False, compare=False)

    def classify(self, instruction: str | None) -> str | None:
        """The id of the first scenario whose pattern occurs in the instruction, or None."""
        if not instruction:
            return None
        text = normalize(instruction)
        for s in self.scenarios:
            if s.pattern.search(text):
                return s.id
        return None

    def get(self, scenario_id: str) -> Scenario:
        """The scenario with this id (UsageError naming the known ids otherwise)."""
        for s in self.scenarios:
            if s.id == scenario_id:
                return s
        known = ", ".join(s.id for s in self.scenarios)
        raise UsageError(f"{self.source}: no scenario {scenario_id!r} (known: {known})")

    def selection(self, table: str) -> dict[str, str]:
        """The protocol selection of one of the paper's tables (session, platform, ...)."""
        return dict(self.protocol.get(table, {}))


def _need(source: str, obj: dict[str, Any], key: str, kind: type, where: str) -> Any:
    value = obj.get(key)
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise UsageError(located(source, f"expected {kind.__name__}, got {value!r}", field=where))
    return value


def _scenario(source: str, i: int, raw: Any) -> Scenario:
    where = f"scenarios[{i}]"
    if not isinstance(raw, dict):
        raise UsageError(located(source, "expected an object", field=where))
    sid = _need(source, raw, "id", str, f"{where}.id")
    pattern_text = _need(source, raw, "pattern", str, f"{where}.pattern")
    try:
        pattern = re.compile(pattern_text)
    except re.error as exc:
        raise UsageError(
            located(source, f"bad regular expression: {exc}", field=f"{where}.pattern")
        ) from exc
    node = raw.get("expected_node")
    nearest = raw.get("expected_nearest_class")
    if (node is None) == (nearest is None):
        raise UsageError(
            located(
                source,
                "give exactly one of expected_node (int) and expected_nearest_class (str)",
                field=where,
            )
        )
    if node is not None and (isinstance(node, bool) or not isinstance(node, int)):
        raise UsageError(
            located(source, f"expected int, got {node!r}", field=f"{where}.expected_node")
        )
    if nearest is not None and not isinstance(nearest, str):
        raise UsageError(
            located(
                source, f"expected str, got {nearest!r}", field=f"{where}.expected_nearest_class"
            )
        )
    return Scenario(
        id=sid,
        label=str(raw.get("label", sid)),
        category=str(raw.get("category", "")),
        pattern=pattern,
        expected_method=_need(source, raw, "expected_method", str, f"{where}.expected_method"),
        expected_node=node,
        expected_nearest_class=nearest,
    )


def parse_scenarios(source: str, blob: bytes) -> ScenarioSet:
    """Parse a scenario file's bytes; every defect is a UsageError naming the field."""
    try:
        doc = orjson.loads(blob)
    except orjson.JSONDecodeError as exc:
        raise UsageError(located(source, f"not valid JSON: {exc}")) from exc
    if not isinstance(doc, dict):
        raise UsageError(located(source, "expected a JSON object at the top level"))
    raw_list = doc.get("scenarios")
    if not isinstance(raw_list, list) or not raw_list:
        raise UsageError(located(source, "expected a non-empty list", field="scenarios"))
    scenarios = tuple(_scenario(source, i, raw) for i, raw in enumerate(raw_list))
    ids = [s.id for s in scenarios]
    dupes = sorted({x for x in ids if ids.count(x) > 1})
    if dupes:
        raise UsageError(located(source, f"duplicate scenario ids {dupes}", field="scenarios"))
    protocol = doc.get("protocol", {})
    if not isinstance(protocol, dict) or not all(
        isinstance(v, dict) and all(isinstance(x, str) for x in v.values())
        for v in protocol.values()
    ):
        raise UsageError(located(source, "expected {table: {key: str}}", field="protocol"))
    labels = doc.get("funnel_labels", {})
    if not isinstance(labels, dict) or not all(isinstance(v, str) for v in labels.values()):
        raise UsageError(located(source, "expected {row_type: str}", field="funnel_labels"))
    return ScenarioSet(source, scenarios, protocol, labels)


def load_scenarios(path: Path | None = None) -> ScenarioSet:
    """The scenario set from `path`, or the one shipped with sasctl."""
    if path is None:
        ref = resources.files("sasctl.stats").joinpath("scenarios.json")
        return parse_scenarios("sasctl/stats/scenarios.json", ref.read_bytes())
    try:
        blob = path.read_bytes()
    except OSError as exc:
        raise UsageError(f"{path}: cannot read the scenario file: {exc.strerror}") from exc
    return parse_scenarios(str(path), blob)


def _nearest_node(env: Environment, class_name: str) -> pl.Expr:
    """The nearest node of a POI of `class_name` to each row's start pose (null without a pose).

    Ties go to the smaller obj_id, so the expected node never depends on file order."""
    pois = sorted((p for p in env.pois if p.class_name == class_name), key=lambda p: p.obj_id)
    if not pois:
        return pl.lit(None, dtype=pl.Int64)
    x, y = pl.col("start_x"), pl.col("start_y")
    # arg_min takes the first of equal distances: the smallest obj_id, as the POIs are sorted.
    nearest = pl.concat_list([(p.x - x) ** 2 + (p.y - y) ** 2 for p in pois]).list.arg_min()
    nodes = {i: p.nearest_node_id for i, p in enumerate(pois)}
    return nearest.replace_strict(nodes, default=None, return_dtype=pl.Int64)


def classify(decisions: pl.LazyFrame, scenarios: ScenarioSet, env: Environment) -> pl.LazyFrame:
    """Add `scenario`, `category`, `expected_node`, `correct` and `fast_path` columns, lazily."""
    # A fleet's logs repeat a few instructions: each distinct one is normalised and matched once
    # (the distinct texts are the only thing collected), and the rest is column arithmetic.
    distinct = collect_one(decisions.select(pl.col("instruction").drop_nulls().unique()))
    found = {
        ins: sid
        for ins in distinct["instruction"].to_list()
        if (sid := scenarios.classify(ins)) is not None
    }
    scenario = pl.col("instruction").replace_strict(found, default=None, return_dtype=pl.String)
    of = pl.col("scenario")
    category = of.replace_strict(
        {s.id: s.category for s in scenarios.scenarios}, default=None, return_dtype=pl.String
    )
    fixed = {s.id: s.expected_node for s in scenarios.scenarios if s.expected_node is not None}
    expected = of.replace_strict(fixed, default=None, return_dtype=pl.Int64)
    for s in scenarios.scenarios:
        if s.expected_node is None:  # only these rows need the pose arithmetic
            target = _nearest_node(env, s.expected_nearest_class or "")
            expected = pl.when(of == s.id).then(target).otherwise(expected)
    return (
        decisions.with_columns(scenario.alias("scenario"))
        .with_columns(category.alias("category"), expected.alias("expected_node"))
        .with_columns(
            (pl.col("node_id") == pl.col("expected_node")).alias("correct"),
            fast_path_expr().alias("fast_path"),
        )
    )


def classify_frame(
    decisions: pl.DataFrame, scenarios: ScenarioSet, env: Environment
) -> pl.DataFrame:
    """`classify` of a frame in memory."""
    return collect_one(classify(decisions.lazy(), scenarios, env))
