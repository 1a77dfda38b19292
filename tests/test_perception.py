"""The v4.8 detection filter (sasctl/perception.py): detection sequences, the log, replay."""

from __future__ import annotations

from pathlib import Path

import orjson
import pytest

from sasctl.audit import read_logs
from sasctl.audit.validate import validate_paths
from sasctl.digest.load import load_digest
from sasctl.env import Environment, Perception, Poi, Pose, default_env, load_env
from sasctl.errors import EnvError, UsageError
from sasctl.perception import PerceptionFilter, admitted_from_record
from sasctl.replay.run import replay
from tests.conftest import MEMORY
from tests.run_helpers import DIGEST_B, ScriptedRobot, decisions, make_navigator, records
from tests.test_audit_fastpath import same_as_reference

ENV = default_env()


def det(obj_id: str, cls: str, x: float, y: float, conf: float | None = 0.8) -> Poi:
    attrs = {} if conf is None else {"confidence": conf}
    return Poi(obj_id, cls, ENV.nearest_node(x, y), "none", "dynamic", x, y, attrs, "yolo")


def run(seq: list[list[Poi]], tunables: Perception = Perception()) -> list[list[str]]:
    """The admitted obj_ids after each observation."""
    f = PerceptionFilter(ENV, tunables)
    return [[p.obj_id for p in f.observe(obs).admitted] for obs in seq]


def test_admitted_on_the_third_observation_only() -> None:
    bench = det("bench_1", "bench", 4.0, 3.0)
    assert run([[bench]] * 4) == [[], [], ["bench_1"], ["bench_1"]]
    assert run([[bench]] * 2, Perception(admit_observations=1)) == [["bench_1"], ["bench_1"]]


def test_flicker_never_gets_in_and_a_brief_gap_does_not_throw_an_object_out() -> None:
    ghost = det("chair_yolo_7", "person", 3.0, 2.0)
    # seen, gone for three observations (forgotten), seen again: never three sightings
    seq = [[ghost], [], [], [], [ghost], [], [], []]
    assert run(seq) == [[]] * 8
    bench = det("bench_1", "bench", 4.0, 3.0)
    seq = [[bench], [bench], [bench], [], [], [bench], [], [], []]
    assert run(seq) == [[], []] + [["bench_1"]] * 6 + [[]]
    f = PerceptionFilter(ENV, Perception())
    for obs in seq:
        last = f.observe(obs)
    assert last.dropped[0]["reason"] == "expired: unseen in 3 observations"


def test_drift_stays_one_object_and_follows_the_latest_sighting() -> None:
    f = PerceptionFilter(ENV, Perception())
    out = [f.observe([det(f"bench_{i}", "bench", 3.0 + 0.9 * i, 3.0)]) for i in range(5)]
    # 0.9 m per observation, 3.6 m in all: always within 1.5 m of the previous sighting
    assert [len(o.admitted) for o in out] == [0, 0, 1, 1, 1]
    (bench,) = out[-1].admitted
    assert bench.obj_id == "bench_0" and bench.x == pytest.approx(6.6)
    assert bench.nearest_node_id == ENV.nearest_node(6.6, 3.0)
    # the detector renamed it each time: logged as merged into the track
    assert out[1].merged == ({"obj_id": "bench_1", "class_name": "bench", "x": 3.9, "y": 3.0,
                              "into": "bench_0"},)  # fmt: skip
    assert out[-1].seen == (5,)


def test_duplicates_in_one_observation_are_one_object() -> None:
    a, b = det("bench_a", "bench", 4.0, 3.0), det("bench_b", "bench", 4.0, 4.2)
    far = det("bench_c", "bench", 4.0, 6.0)  # 1.8 m from bench_b: a second bench
    f = PerceptionFilter(ENV, Perception())
    for _ in range(3):
        got = f.observe([b, far, a])
    assert [p.obj_id for p in got.admitted] == ["bench_a", "bench_c"]
    assert got.seen == (3, 3)
    assert [m["obj_id"] for m in got.merged] == ["bench_b"]
    assert got.merged[0]["into"] == "bench_a"
    # two classes never merge, however close
    assert run([[a, det("cart_1", "cart", 4.0, 3.1)]] * 3)[-1] == ["bench_a", "cart_1"]


def test_a_detection_on_top_of_a_static_poi_is_that_poi() -> None:
    # plant_5 is surveyed at (6.55, 4.8); YOLO sees a potted plant 0.3 m away
    on_top = det("plant_yolo_3", "potted plant", 6.6, 4.5)
    elsewhere = det("plant_yolo_4", "potted plant", 1.0, 3.0)
    for tunables in (Perception(), Perception(static_precedence=False)):
        f = PerceptionFilter(ENV, tunables)
        for _ in range(3):
            got = f.observe([on_top, elsewhere])
        assert got.merged == (
            {"obj_id": "plant_yolo_3", "class_name": "potted plant", "x": 6.6, "y": 4.5,
             "into": "plant_5"},
        )  # fmt: skip
    # with precedence the far plant is dropped; without it, it is a new object after 3 sightings
    assert run([[elsewhere]] * 3) == [[], [], []]
    assert run([[elsewhere]] * 3, Perception(static_precedence=False))[-1] == ["plant_yolo_4"]
    assert PerceptionFilter(ENV, Perception()).observe([elsewhere]).dropped == (
        {"obj_id": "plant_yolo_4", "class_name": "potted plant", "x": 1.0, "y": 3.0,
         "reason": "static_precedence: 'potted plant'"},
    )  # fmt: skip


def test_the_log_round_trips_to_the_same_objects() -> None:
    f = PerceptionFilter(ENV, Perception(admit_observations=1))
    got = f.observe([det("bench_1", "bench", 4.0, 3.0), det("cart_1", "cart", 2.0, 2.0, None)])
    rec = orjson.loads(orjson.dumps(got.record()))
    back = admitted_from_record(rec["admitted"])
    assert back == got.admitted
    assert [p.attributes for p in back] == [p.attributes for p in got.admitted]


def test_tunables_come_from_policy_yaml(tmp_path: Path) -> None:
    tiny = Path(__file__).parent.parent / "fixtures" / "env" / "tiny"
    env_dir = tmp_path / "env"
    env_dir.mkdir()
    for p in tiny.iterdir():
        (env_dir / p.name).write_bytes(p.read_bytes())
    policy = env_dir / "policy.yaml"
    base = policy.read_text()
    policy.write_text(
        base + "tunables:\n  perception:\n    static_precedence: false\n"
        "    merge_radius_m: 0.5\n    admit_observations: 2\n"
    )
    assert load_env(env_dir).policy.perception == Perception(False, 0.5, 2)
    for bad, field in (
        ("admit_observations: 0", "admit_observations"),
        ("admit_observations: 2.5", "admit_observations"),
        ("merge_radius_m: -1", "merge_radius_m"),
        ("static_precedence: 1", "static_precedence"),
    ):
        policy.write_text(base + f"tunables:\n  perception:\n    {bad}\n")
        with pytest.raises(EnvError, match=rf"policy.yaml: tunables.perception.{field}"):
            load_env(env_dir)


class SeeingRobot(ScriptedRobot):
    """A scripted robot that also reports one observation of live detections per call."""

    def __init__(self, env: Environment, observations: list[list[Poi]], start: Pose) -> None:
        super().__init__(env, start=start)
        self.observations = observations

    def detections(self) -> tuple[Poi, ...]:
        return tuple(self.observations.pop(0)) if self.observations else ()


def test_admitted_objects_reach_the_resolver_and_replay_reproduces_them(tmp_path: Path) -> None:
    bench = det("bench_1", "bench", 4.5, 3.3)
    chair = det("chair_yolo_9", "chair", 4.4, 3.0)  # lab_chair is static: never admitted
    robot = SeeingRobot(ENV, [[bench, chair]] * 4, Pose(2.2, 4.8, 0.0))
    logs = tmp_path / "session_v48"
    nav = make_navigator(logs, robot=robot, digest=load_digest(DIGEST_B))
    nav.start()
    nav.run_all(["go to the bench", "go to the bench", "go to the bench", "go to the chair"])
    log = next(logs.glob("*.jsonl"))
    got = decisions(log)
    assert [d["resolution_method"] for d in got[:3]] == ["escalated"] * 2 + ["L3a_deterministic"]
    assert got[2]["node_id"] == bench.nearest_node_id and got[2]["extra"]["resolution_step"] == 5
    assert got[3]["node_id"] == 15 and got[3]["extra"]["resolution_step"] == 5  # lab_chair
    assert validate_paths([log]).valid
    assert same_as_reference(log)  # the fast reader reads `perception` as the reference does
    frame = read_logs([log]).decisions
    assert frame["perception_admitted"].to_list()[2][0]["obj_id"] == "bench_1"
    report = replay(logs, MEMORY, ENV)
    assert [e.verdict for e in report.entries] == ["agree"] * 4
    # Without the logged admitted objects the bench decision could not be reproduced.
    lines = [orjson.loads(x) for x in log.read_bytes().splitlines()]
    for r in lines:
        r.pop("perception", None)
    stripped = tmp_path / "stripped" / log.name
    stripped.parent.mkdir()
    stripped.write_bytes(b"".join(orjson.dumps(r) + b"\n" for r in lines))
    verdicts = [e.verdict for e in replay(stripped.parent, MEMORY, ENV).entries]
    assert verdicts[2] == "disagree"
    assert len(records(log)) == 7


def test_run_with_a_detection_script_and_replay(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from sasctl.cli import app

    fixtures = Path(__file__).parent.parent / "fixtures" / "perception"
    logs = tmp_path / "session_p"
    args = ["run", "--platform", "xplorer-c", "--seed", "7", "--logs", str(logs),
            "--detections", str(fixtures / "corridor.jsonl"),
            "--file", str(fixtures / "bench.txt"), "-q"]  # fmt: skip
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    (log,) = logs.glob("*.jsonl")
    got = decisions(log)
    assert [d["resolution_method"] for d in got] == ["escalated"] * 2 + ["L3a_deterministic"] * 2
    assert [d["node_id"] for d in got[2:]] == [12, 15]  # the admitted bench, the static chair
    p1, p2, p3, _ = (d["perception"] for d in got)
    assert p1["merged"][0]["into"] == "plant_5"  # a YOLO plant on top of the surveyed one
    assert p2["merged"][0]["obj_id"] == "yolo_bench_2"  # a duplicate 0.7 m away
    assert [a["obj_id"] for a in p3["admitted"]] == ["yolo_bench_1"]
    assert records(log)[1]["backend_settings"]["detections"].endswith("corridor.jsonl")
    assert [e.verdict for e in replay(logs, MEMORY, ENV).entries] == ["agree"] * 4
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"objects": []}\n"nope"\n')
    res = CliRunner().invoke(app, ["run", "--platform", "x", "--logs", str(tmp_path / "l"),
                                   "--detections", str(bad)])  # fmt: skip
    assert isinstance(res.exception, UsageError)
    assert str(res.exception).startswith(f"{bad}:2:")
    res = CliRunner().invoke(
        app,
        [
            "run",
            "--platform",
            "x",
            "--backend",
            "bridge",
            "--bridge-url",
            "http://127.0.0.1:9",
            "--detections",
            str(bad),
        ],
    )
    assert isinstance(res.exception, UsageError) and "--backend sim" in str(res.exception)


def test_two_objects_that_drift_together_become_one() -> None:
    f = PerceptionFilter(ENV, Perception())
    a, b = det("bench_a", "bench", 3.0, 3.0), det("bench_b", "bench", 5.0, 3.0)
    for _ in range(3):
        got = f.observe([a, b])
    assert [p.obj_id for p in got.admitted] == ["bench_a", "bench_b"]  # 2.0 m apart: two
    got = f.observe([a, det("bench_b", "bench", 4.2, 3.0)])  # now 1.2 m apart: one object
    assert [p.obj_id for p in got.admitted] == ["bench_a"]
    assert got.merged == ({"obj_id": "bench_b", "class_name": "bench", "x": 4.2, "y": 3.0,
                           "into": "bench_a"},)  # fmt: skip
    # an exact duplicate in one observation is one object even with a zero merge radius
    twin = PerceptionFilter(ENV, Perception(merge_radius_m=0.0))
    same = det("cart_1", "cart", 2.0, 2.0)
    assert len(twin.observe([same, same]).merged) == 1
