"""Ollama as people run it, and OpenAI-compatible servers, against the loopback fake."""

from __future__ import annotations

import base64
import json
from pathlib import Path
from typing import Any

import pytest

from sasctl.errors import UsageError
from sasctl.navigate.backends import BackendOptions
from sasctl.navigate.session import RunOptions, run_session
from sasctl.vlm.errors import VlmError
from sasctl.vlm.fake_ollama import FakeOllama
from sasctl.vlm.ollama import OllamaBackend
from sasctl.vlm.openai import OpenAIBackend
from sasctl.vlm.prompt import DECISION_SCHEMA, NO_IMAGE_NOTE
from sasctl.vlm.script import Script
from sasctl.vlm.settings import DEFAULT_KEEP_ALIVE, VlmSettings, parse_vlm_options
from sasctl.vlm.spec import open_vlm
from tests.conftest import FIXTURES

SIT = "Take me somewhere I can sit and relax"
SCRIPT = FIXTURES / "vlm" / "sit_and_relax.jsonl"
USER = [{"role": "user", "content": f'TASK:\nThe operator said: "{SIT}"\n'}]


def _decisions(logs: Path) -> list[dict[str, Any]]:
    recs = [
        json.loads(ln) for f in sorted(logs.glob("*.jsonl")) for ln in f.read_text().splitlines()
    ]
    return [r for r in recs if r["_type"] == "decision"]


def test_vlm_options_are_typed_and_checked() -> None:
    s = parse_vlm_options(
        ["temperature=0", "seed=7", "num_ctx=8192", "think=true", "keep_alive=-1"]
    )
    assert s.options == {"temperature": 0.0, "num_predict": 500, "num_ctx": 8192, "seed": 7}
    assert (s.think, s.keep_alive) == (True, -1)
    assert parse_vlm_options(["think=high", "keep_alive=30m"]).think == "high"
    assert parse_vlm_options([]) == VlmSettings() and VlmSettings().keep_alive == DEFAULT_KEEP_ALIVE
    for bad, needle in (
        (["temprature=0"], "unknown option; accepted: temperature, seed"),
        (["seed=x"], "seed=x: expected an integer"),
        (["think=maybe"], "expected true, false or low/medium/high"),
        (["temperature"], "expected KEY=VALUE"),
    ):
        with pytest.raises(UsageError, match=needle):
            parse_vlm_options(bad)


def test_ollama_gets_the_reply_schema_keep_alive_and_options() -> None:
    with FakeOllama(Script.load(SCRIPT)) as fake:
        backend = OllamaBackend(fake.url, "qwen3.5:4b", think="low", keep_alive="8h")
        reply = backend.chat(USER, [b"\xff\xd8jpeg"], {"seed": 7}, DECISION_SCHEMA)
        (seen,) = fake.chats()
    assert json.loads(reply.text)["node_id"] == 9
    body = seen.body or {}
    assert body["format"] == DECISION_SCHEMA and body["keep_alive"] == "8h"
    assert body["think"] == "low" and body["options"] == {"seed": 7}
    assert body["messages"][0]["images"] == [base64.b64encode(b"\xff\xd8jpeg").decode()]


def test_a_server_rejecting_schemas_falls_back_to_json_once() -> None:
    with FakeOllama(Script.load(SCRIPT), reject_schema=True) as fake:
        backend = OllamaBackend(fake.url, "qwen3.5:4b")
        first = backend.chat(USER, [], {}, DECISION_SCHEMA)
        backend.chat(USER, [], {}, DECISION_SCHEMA)
        formats = [(c.status, (c.body or {})["format"]) for c in fake.chats()]
    assert json.loads(first.text)["node_id"] == 9
    # rejected once, asked again with "json", and "json" straight away from then on
    assert formats == [(400, DECISION_SCHEMA), (200, "json"), (200, "json")]


def test_a_text_only_model_is_warned_about_and_sent_no_images() -> None:
    with FakeOllama(Script.load(SCRIPT), capabilities=("completion",)) as fake:
        setup = open_vlm(fake.spec())
        assert setup is not None
        (warning,) = setup.warnings
        assert "'qwen3.5:4b'" in warning and "takes no images (capabilities: completion)" in warning
        setup.backend.chat(USER, [b"jpeg"], {}, None)
        (seen,) = fake.chats()
    assert "images" not in (seen.body or {})["messages"][0]
    with FakeOllama(Script.load(SCRIPT)) as fake:
        setup = open_vlm(fake.spec())
        assert setup is not None and setup.warnings == ()


def test_openai_compatible_endpoint_image_as_data_url_and_schema() -> None:
    with FakeOllama(Script.load(SCRIPT)) as fake:
        backend = OpenAIBackend(fake.url, "qwen3.5:4b")
        assert backend.preflight()["vlm_model"] == "qwen3.5:4b"
        opts = {"temperature": 0.3, "num_predict": 500, "num_ctx": 16384}
        reply = backend.chat(USER, [b"\xff\xd8jpeg"], opts, DECISION_SCHEMA)
        (seen,) = fake.chats()
    assert seen.path == "/v1/chat/completions" and json.loads(reply.text)["node_id"] == 9
    body = seen.body or {}
    text, image = body["messages"][0]["content"]
    assert text == {"type": "text", "text": USER[0]["content"]}
    assert (
        image["image_url"]["url"]
        == "data:image/jpeg;base64," + base64.b64encode(b"\xff\xd8jpeg").decode()
    )
    assert body["response_format"]["json_schema"]["schema"] == DECISION_SCHEMA
    assert (body["temperature"], body["max_tokens"]) == (0.3, 500) and "num_ctx" not in body
    assert reply.timing["eval_count"] > 0 and reply.queue_ms == 0.0


def test_openai_schema_fallback_and_unknown_model() -> None:
    with FakeOllama(Script.load(SCRIPT), ("a", "b"), reject_schema=True) as fake:
        backend = OpenAIBackend(fake.url, "a")
        backend.chat(USER, [], {}, DECISION_SCHEMA)
        kinds = [(c.status, (c.body or {})["response_format"]["type"]) for c in fake.chats()]
        assert kinds == [(400, "json_schema"), (200, "json_object")]
        with pytest.raises(VlmError, match=r"model 'c' is not served by .* \(it serves a, b\)"):
            OpenAIBackend(fake.url, "c").preflight()


@pytest.mark.parametrize("scheme", ["ollama", "openai"])
def test_a_simulated_mission_through_either_server(scheme: str, tmp_path: Path) -> None:
    # The sim has no camera: the confirmation prompt must say so rather than ask what it sees.
    with FakeOllama(Script.load(SCRIPT)) as fake:
        summary = run_session(
            RunOptions(
                platform_id="xplorer-c",
                logs_dir=tmp_path,
                vlm=fake.spec(scheme=scheme),
                vlm_settings=parse_vlm_options(["temperature=0", "seed=1"]),
                robot=BackendOptions(miss_prob=0.0),
            ),
            [SIT],
        )
        chats = fake.chats()
    assert summary.methods == {"L3b_vlm": 1} and summary.outcomes == {"mission_complete": 1}
    (d,) = _decisions(tmp_path)
    assert d["node_id"] == 9 and d["vlm_response"]["options"]["temperature"] == 0.0
    decision, confirm = chats
    assert decision.kind == "decision" and confirm.kind == "confirm"
    confirm_text = json.dumps((confirm.body or {})["messages"])
    assert NO_IMAGE_NOTE[:40] in confirm_text and "Identify max 3" not in confirm_text
