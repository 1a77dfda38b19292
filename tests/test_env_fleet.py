"""Fleet-sized maps (issue 16): the typed decoder agrees with the checker, and the map cache
gives back what a fresh load gives."""

from __future__ import annotations

from pathlib import Path

import pytest

from bench.synth_map import write_map
from sasctl import cache
from sasctl.env import Environment, Pose, load, load_env, typed
from sasctl.env.model import Node
from sasctl.env.world import env_files
from sasctl.errors import EnvError
from sasctl.resolve.resolver import Resolver
from tests.conftest import ROOT

FIXTURES = ROOT / "fixtures"
GRAPHS = sorted(
    [
        *(FIXTURES / "nav2" / "graphs").glob("*.geojson"),
        *(FIXTURES / "env").glob("*/route_graph.geojson"),
        *(FIXTURES / "hostile" / "maps").glob("*/*graph*.geojson"),
        load.BUNDLED / "route_graph.geojson",
    ]
)
POIS = sorted(
    [
        *(FIXTURES / "env").glob("*/semantic_objects_static.geojson"),
        *(FIXTURES / "hostile" / "maps").glob("*/semantic_objects_static.geojson"),
        load.BUNDLED / "semantic_objects_static.geojson",
    ]
)
CASES = ("go to node 17", "go to room_13", "go to plant_21", "take me to the closest plant",
         "go to the kitchen sink", "junction", "room 13")  # fmt: skip


def _checked(path: Path) -> tuple[dict[int, Node], list[object], list[str]] | EnvError:
    try:
        nodes, edges, notes = load.checked_graph(path, path.read_bytes())
    except EnvError as err:
        return err
    return nodes, list(edges), notes


def test_there_are_maps_to_compare() -> None:
    assert len(GRAPHS) > 100 and len(POIS) > 50


@pytest.mark.parametrize("path", GRAPHS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_a_graph_the_typed_decoder_takes_is_the_checkers(path: Path) -> None:
    # Every hostile map the checker refuses must be refused (None) by the typed path too, so
    # the checker reads it and names the field; whatever it takes, it reads the same.
    feats = typed.graph_features(path.read_bytes())
    fast = None if feats is None else load.typed_graph(path, feats)
    slow = _checked(path)
    if fast is None:
        return
    assert not isinstance(slow, EnvError), slow
    nodes, edges, notes = fast
    assert (nodes, list(edges), notes) == slow


@pytest.mark.parametrize("path", POIS, ids=lambda p: p.parent.name)
def test_pois_the_typed_decoder_takes_are_the_checkers(path: Path) -> None:
    graph = env_files(path.parent).graph
    base = _checked(graph)
    if isinstance(base, EnvError):
        return
    nodes = base[0]
    feats = typed.poi_features(path.read_bytes())
    fast = None if feats is None else load.typed_pois(feats, nodes)
    try:
        slow = load.checked_pois(path, path.read_bytes(), nodes)
    except EnvError:
        assert fast is None
        return
    if fast is not None:
        assert fast == slow
        assert [(p.attributes, p.source) for p in fast] == [(p.attributes, p.source) for p in slow]


@pytest.fixture(scope="module")
def fleet(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 2,500-node synthetic fleet map (500 plants), small enough for a test."""
    return write_map(tmp_path_factory.mktemp("fleet"), 2_500)


def _same(a: Environment, b: Environment) -> None:
    assert a.nodes == b.nodes and list(a.edges) == list(b.edges) and a.notes == b.notes
    assert a.pois == b.pois
    assert [(p.attributes, p.source) for p in a.pois] == [(p.attributes, p.source) for p in b.pois]


def _answers(env: Environment) -> list[tuple[int | None, int | None, str]]:
    r = Resolver(env)
    return [(x.node_id, x.step, x.reason) for x in (r.resolve(c, Pose(7.0, 9.0)) for c in CASES)]


def _typed_and_cached(monkeypatch: pytest.MonkeyPatch, cache_home: Path) -> None:
    monkeypatch.setattr(load, "TYPED_FROM_BYTES", 0)
    monkeypatch.setattr(load, "CACHED_FROM_BYTES", 0)
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache_home))


def test_the_typed_load_of_a_fleet_map_is_the_checked_one(
    fleet: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(cache.OFF_VAR, "0")
    monkeypatch.setattr(load, "TYPED_FROM_BYTES", 1 << 40)
    checked = load_env(fleet)
    monkeypatch.setattr(load, "TYPED_FROM_BYTES", 0)
    fast = load_env(fleet)
    assert type(fast.edges).__name__ == "EdgeRows" and type(checked.edges) is tuple
    _same(fast, checked)
    assert len(fast.nodes) == 2_500 and len(fast.pois) == 750
    assert _answers(fast) == _answers(checked)


def test_a_cached_map_and_its_labels_are_a_fresh_load(
    fleet: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(cache.OFF_VAR, "0")
    fresh = load_env(fleet)
    want = _answers(fresh)
    _typed_and_cached(monkeypatch, tmp_path)
    monkeypatch.delenv(cache.OFF_VAR)
    first = load_env(fleet)
    assert first.content_key is not None and _answers(first) == want
    entries = sorted(tmp_path.glob("sasctl/*/*.pickle"))
    assert [p.parent.name for p in entries] == ["labels", "maps"]
    again = load_env(fleet)  # from the cache, labels too
    _same(again, fresh)
    from sasctl.resolve import labels

    def compiled(*_: object) -> None:
        raise AssertionError("the labels were compiled again, not read from the cache")

    with monkeypatch.context() as m:
        m.setattr(labels.Labels, "_compile", compiled)
        assert _answers(again) == want
    for p in entries:  # torn entries are rebuilt, not trusted
        p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2])
    torn = load_env(fleet)
    _same(torn, fresh)
    assert _answers(torn) == want


def test_an_unwritable_or_disabled_cache_is_skipped(
    fleet: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("")
    _typed_and_cached(monkeypatch, blocker)
    env = load_env(fleet)
    assert len(env.nodes) == 2_500 and _answers(env)[0] == (17, 1, "node 17")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv(cache.OFF_VAR, "0")
    env = load_env(fleet)
    assert env.content_key is None and not (tmp_path / "cache").exists()


def test_a_map_whose_builders_have_no_source_is_not_cached(
    fleet: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _typed_and_cached(monkeypatch, tmp_path)
    monkeypatch.setattr(load, "_BUILDERS", ("no_such_module.py",))
    env = load_env(fleet)
    assert env.content_key is None and _answers(env)[0] == (17, 1, "node 17")
    assert not list(tmp_path.glob("sasctl/*/*.pickle"))


def test_the_cache_key_covers_the_bytes_and_the_code(tmp_path: Path) -> None:
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("x = 2\n")
    assert cache.key((b"map",), (str(a),)) != cache.key((b"map",), (str(b),))
    assert cache.key((b"map",), (str(a),)) != cache.key((b"map2",), (str(a),))
    assert cache.key((b"ab", b"c"), ()) != cache.key((b"a", b"bc"), ())


def test_a_copy_of_a_cached_map_names_its_own_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # turtlebot4's graph repeats edge ids: the loader's note names the file it read
    graph = (FIXTURES / "nav2" / "graphs" / "turtlebot4_graph.geojson").read_bytes()
    _typed_and_cached(monkeypatch, tmp_path / "cache")
    for name in ("a", "b", "a"):
        path = tmp_path / name / "route_graph.geojson"
        path.parent.mkdir(exist_ok=True)
        path.write_bytes(graph)
        (_, _, notes, _), digest = load.load_map(path, None)
        assert digest is not None and notes and all(str(path) in n for n in notes), notes
