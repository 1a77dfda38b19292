"""`--cascade semantic` builds the semantic step only when it has something to do: an instruction
Steps 1-6 answer that only asks for a place by its name ("go to cb204") costs what it costs
under Algorithm 1 (`resolve.plain`), and the answer is the one the guards would give."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from sasctl.env import Environment, default_env, load_env
from sasctl.resolve.plain import CLAUSE_WORDS, REQUESTS, PlainRequests
from sasctl.resolve.resolver import Resolver
from sasctl.resolve.semantic import clauses
from sasctl.resolve.types import Resolution
from sasctl.text import normalize
from tests.conftest import FIXTURES
from tests.resolve_support import promotions
from tests.test_semantic import MID

# What the semantic machinery imports: the step's package, its vocabulary's YAML, the model's.
MACHINERY = ("sasctl.resolve.semantic", "yaml", "numpy", "onnxruntime")


def _imported(*argv: str, stdin: str = "") -> tuple[str, list[str]]:
    """Run `sasctl ARGV` in a fresh interpreter: its stdout, and the machinery it imported."""
    code = (
        "import sys\n"
        "from sasctl.cli import main\n"
        "try:\n"
        f"    main({list(argv)!r})\n"
        "except SystemExit as e:\n"
        "    assert e.code == 0, e.code\n"
        "finally:\n"
        f"    print(sorted(m for m in sys.modules if m.startswith({MACHINERY!r})))\n"
    )
    p = subprocess.run(
        [sys.executable, "-c", code], input=stdin, capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0, p.stderr
    *out, mods = p.stdout.splitlines()
    return "\n".join(out), ast.literal_eval(mods)


def test_a_plain_request_for_a_name_builds_no_step() -> None:
    out, mods = _imported("resolve", "go to cb204", "--cascade", "semantic")
    assert "node 5 cb204" in out and mods == []
    lines = "go to cb204\nTake me to lab_cb204.\nnode 5\ngo to the radiator\n"
    out, mods = _imported("resolve", "--file", "-", "--cascade", "semantic", stdin=lines)
    assert out.count("L3a_deterministic") == 4 and mods == []


def test_the_step_is_built_when_steps_1_6_fail_or_a_guard_has_work() -> None:
    # The control: the same subprocess sees the machinery when the step runs ...
    out, mods = _imported("resolve", "I need a seat", "--cascade", "semantic", "--pose", "4.5,1.65")
    assert "L3a_semantic" in out and "sasctl.resolve.semantic.step" in mods and "numpy" in mods
    # ... and when a Step 2 answer has more words than a request and the name.
    _, mods = _imported("resolve", "I was at cb204, now I need the loo", "--cascade", "semantic")
    assert "sasctl.resolve.semantic.step" in mods


def _maps(tmp: Path) -> list[tuple[str, Environment]]:
    nav2 = tmp / "nav2"
    nav2.mkdir()
    graph = FIXTURES / "nav2" / "graphs" / "sample_graph.geojson"  # metadata classes as POIs
    (nav2 / graph.name).write_bytes(graph.read_bytes())
    # The tiny map with names holding the guards' structure words: a subordinator, a contrast
    # word (both open a clause mid-sentence: `plain.CLAUSE_WORDS`), a landmark word.
    odd = tmp / "odd"
    odd.mkdir()
    tiny = FIXTURES / "env" / "tiny"
    for f in tiny.iterdir():
        (odd / f.name).write_bytes(f.read_bytes())
    doc = json.loads((tiny / "route_graph.geojson").read_bytes())
    names = iter(["after_noon", "yard_but_west", "behind_stage"])
    for f in doc["features"]:
        if f["geometry"]["type"] == "Point":
            f["properties"]["name"] = next(names, f["properties"]["name"])
    (odd / "route_graph.geojson").write_text(json.dumps(doc))
    return [
        ("fiir", default_env()),
        ("fiir_v2", load_env(FIXTURES / "env" / "fiir_v2")),
        ("tiny", load_env(tiny)),
        ("odd", load_env(odd)),
        ("nav2", load_env(nav2)),
    ]


def _same(r: Resolution) -> tuple[Any, ...]:
    return (r.node_id, r.method, r.step, r.reason, r.rewrites, r.resolved_text, r.semantic,
            r.candidates)  # fmt: skip


@pytest.fixture(scope="module")
def maps(tmp_path_factory: pytest.TempPathFactory) -> list[tuple[str, Environment]]:
    return _maps(tmp_path_factory.mktemp("maps"))


def test_every_plain_request_on_every_map_is_answered_as_the_guards_answer_it(
    maps: list[tuple[str, Environment]],
) -> None:
    """Each request form before each node name and obj_id (as typed, capitalised, with a final
    "!"), on every shipped map: where the shortcut applies, the guards give the same answer."""
    for name, env in maps:
        kept = promotions() if name == "fiir" else ()
        fast = Resolver(env, kept, semantic=True)
        full = Resolver(env, kept, semantic=True)
        full._asks_by_name = lambda *_: False  # type: ignore[method-assign]
        labels = [n.name for n in env.nodes.values()] + [p.obj_id for p in env.pois]
        shortcut = 0
        for label in labels:
            for form in sorted(REQUESTS):
                text = " ".join((*form, label))
                for variant in (text, text.capitalize() + ".", text + "!"):
                    got = fast.resolve(variant, MID, explain=True)
                    words = tuple(normalize(variant).split())
                    if got.node_id is None or not fast._asks_by_name(
                        variant, words, got.node_id, got.step or 0
                    ):
                        continue
                    shortcut += 1
                    want = full.resolve(variant, MID, explain=True)
                    assert _same(got) == _same(want), (name, variant)
        # Most names take it (a Nav2 graph's numbered nodes are Step 1's "node N").
        assert shortcut > len(labels) or name == "nav2", (name, shortcut)


@pytest.mark.parametrize(
    "text",
    [
        "go, to cb204",  # a clause "go" and a clause "to cb204": the guards see two
        "go to cb204; now",
        "go to (cb204)",
        "go to cb204 - please",
        "go to cb204, please",
        "go from cb204",  # a landmark word
        "take me to my cb204",
        "node 5",  # Step 1 is not guarded anyway
    ],
)
def test_what_is_not_a_plain_request(text: str) -> None:
    env = default_env()
    plain = PlainRequests(env, Resolver(env).labels)
    words = tuple(normalize(text).split())
    assert not any(plain.asks_by_name(text, words, n, s) for n in env.nodes for s in (1, 2, 3))


def test_the_clause_words_are_the_guards_own() -> None:
    assert CLAUSE_WORDS >= clauses._CONTRAST | clauses._SUBORDINATE_MID


def test_a_plain_request_for_a_class_the_node_lacks_goes_to_the_guards() -> None:
    env = default_env()
    plain = PlainRequests(env, Resolver(env).labels)
    assert plain.own_classes(("go", "to", "radiator"), frozenset({"radiator"}))
    assert not plain.own_classes(("go", "to", "radiator"), frozenset({"window"}))
    assert plain.own_classes(("go", "to", "cb204"), frozenset({"laboratory"}))
    assert plain.own_classes(("go", "to", "lab", "cb204"), frozenset({"laboratory"}))  # synonym
    assert not plain.own_classes(("go", "to", "the", "loo"), frozenset({"window"}))
