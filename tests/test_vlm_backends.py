"""The real Ollama client against the loopback fake server; replay; scripts; the limiter."""

from __future__ import annotations

import base64
import socket
import threading
from pathlib import Path
from typing import Any

import httpx
import pytest

from sasctl.errors import UsageError
from sasctl.vlm.errors import VlmError
from sasctl.vlm.fake_ollama import FakeOllama
from sasctl.vlm.limiter import LimitedBackend
from sasctl.vlm.ollama import OllamaBackend, server_queue_ms
from sasctl.vlm.prompt import confirmation_prompt, decision_prompt, prompt_sha256
from sasctl.vlm.replay import ReplayBackend
from sasctl.vlm.script import Script
from sasctl.vlm.spec import open_vlm, parse_ollama
from sasctl.vlm.types import VlmReply
from tests import make_vlm_fixtures
from tests.conftest import FIXTURES

SIT = "Take me somewhere I can sit and relax"
OPTIONS = {"temperature": 0.3, "num_predict": 500, "num_ctx": 16384}
JPEG = b"\xff\xd8\xff\xe0fake-jpeg\xff\xd9"


def user(prompt: str) -> list[dict[str, Any]]:
    return [{"role": "user", "content": prompt}]


@pytest.fixture
def prompt() -> str:
    from sasctl.contract import build_manifest
    from sasctl.env import Pose, default_env

    return decision_prompt(SIT, build_manifest(default_env()), Pose(2.29, 1.63, 3.03))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_wire_format_of_a_chat_request(prompt: str) -> None:
    script = Script.from_items([{"instruction": SIT, "reply": {"node_id": 9, "reason": "seat"}}])
    with FakeOllama(script) as fake:
        client = OllamaBackend(fake.url, "qwen3.5:4b", timeout_s=10)
        reply = client.chat(user(prompt), [JPEG], OPTIONS)
        client.close()
        (seen,) = fake.chats()
    body = seen.body
    assert body is not None
    assert body["model"] == "qwen3.5:4b"
    assert body["format"] == "json" and body["stream"] is False and body["think"] is False
    assert body["options"] == {"temperature": 0.3, "num_predict": 500, "num_ctx": 16384}
    assert body["messages"][0]["content"] == prompt
    assert base64.b64decode(body["messages"][0]["images"][0]) == JPEG
    assert seen.kind == "decision" and seen.instruction == SIT
    assert reply.text == '{"node_id": 9, "reason": "seat"}'
    assert reply.model == "qwen3.5:4b"
    for k in ("total_duration", "load_duration", "prompt_eval_count", "eval_count"):
        assert isinstance(reply.timing[k], int)
    assert reply.timing["done_reason"] == "stop"


def test_no_image_means_no_images_field(prompt: str) -> None:
    with FakeOllama(Script.from_items([{"kind": "decision", "reply": "{}"}])) as fake:
        OllamaBackend(fake.url, "qwen3.5:4b").chat(user(prompt), [], OPTIONS)
        body = fake.chats()[0].body
    assert body is not None and "images" not in body["messages"][0]


def test_model_not_pulled_is_one_clear_line(prompt: str) -> None:
    with FakeOllama(Script.from_items([{"kind": "decision", "reply": "{}"}])) as fake:
        client = OllamaBackend(fake.url, "gemma-4-e4b")
        with pytest.raises(VlmError) as err:
            client.chat(user(prompt), [], OPTIONS)
        with pytest.raises(VlmError) as pre:
            client.preflight()
    for e in (err, pre):
        msg = str(e.value)
        assert "'gemma-4-e4b' is not pulled" in msg and "ollama pull gemma-4-e4b" in msg
        assert "\n" not in msg


def test_unreachable_server_is_retried_once_then_one_clear_line() -> None:
    port = free_port()  # nothing listens there
    with pytest.raises(VlmError) as err:
        OllamaBackend(f"http://127.0.0.1:{port}", "qwen3.5:4b", timeout_s=2).chat(
            user("x"), [], OPTIONS
        )
    assert f"cannot reach Ollama at http://127.0.0.1:{port}" in str(err.value)
    assert "ollama serve" in str(err.value)


def test_one_retry_on_a_connection_error_then_success() -> None:
    attempts: list[int] = []

    def handler(request: httpx.Request) -> httpx.Response:
        attempts.append(1)
        if len(attempts) == 1:
            raise httpx.ConnectError("connection refused", request=request)
        return httpx.Response(200, json={"model": "m", "message": {"content": "{}"}, "done": True})

    client = OllamaBackend("http://gpu-box:11434", "m", transport=httpx.MockTransport(handler))
    assert client.chat(user("x"), [], OPTIONS).text == "{}"
    assert len(attempts) == 2

    attempts.clear()

    def always_down(request: httpx.Request) -> httpx.Response:
        attempts.append(1)
        raise httpx.ConnectError("connection refused", request=request)

    client = OllamaBackend("http://gpu-box:11434", "m", transport=httpx.MockTransport(always_down))
    with pytest.raises(VlmError, match="cannot reach Ollama at http://gpu-box:11434"):
        client.chat(user("x"), [], OPTIONS)
    assert len(attempts) == 2  # exactly one retry


def test_timeout_is_not_retried_and_says_which_option(prompt: str) -> None:
    script = Script.from_items([{"instruction": SIT, "reply": "{}", "delay_s": 2.0}])
    with FakeOllama(script) as fake:
        with pytest.raises(VlmError) as err:
            OllamaBackend(fake.url, "qwen3.5:4b", timeout_s=0.3).chat(user(prompt), [], OPTIONS)
        assert fake.count() == 1
    assert "did not answer within 0.3 s" in str(err.value) and "--vlm-timeout" in str(err.value)


def test_server_errors_and_non_json_bodies() -> None:
    def broken(request: httpx.Request) -> httpx.Response:
        if request.url.path == "/api/chat":
            return httpx.Response(500, json={"error": "CUDA out of memory"})
        return httpx.Response(200, text="<html>")

    client = OllamaBackend("http://h:1", "m", transport=httpx.MockTransport(broken))
    with pytest.raises(VlmError, match="HTTP 500: CUDA out of memory"):
        client.chat(user("x"), [], OPTIONS)
    with pytest.raises(VlmError, match="not JSON"):
        client.preflight()


def test_preflight_reports_startup_provenance() -> None:
    with FakeOllama(Script.from_items([{"kind": "decision", "reply": "{}"}])) as fake:
        prov = OllamaBackend(fake.url, "qwen3.5:4b").preflight()
    assert prov["vlm_model"] == "qwen3.5:4b"
    assert prov["ollama_version"] == "0.12.3-fake"
    assert prov["vlm_quantization"] == "Q4_K_M"
    assert isinstance(prov["vlm_model_digest"], str) and len(prov["vlm_model_digest"]) == 64


def test_queueing_at_the_server_is_reported(prompt: str) -> None:
    # Two requests held until both arrived, one inference slot: one waits for the other.
    script = Script.from_items(
        [{"instruction": SIT, "reply": "{}", "delay_s": 0.3, "hold_until": 2}]
    )
    replies: list[VlmReply] = []
    with FakeOllama(script, parallel=1) as fake:

        def call() -> None:
            replies.append(OllamaBackend(fake.url, "qwen3.5:4b").chat(user(prompt), [], OPTIONS))

        threads = [threading.Thread(target=call) for _ in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert fake.max_in_flight == 1
        server_side = sorted(s.queue_ms for s in fake.chats())
    waits = sorted(r.queue_ms for r in replies)
    assert waits[1] >= 0.3 * 1000 * 0.9  # the second waited for the first's whole inference
    assert waits[1] == pytest.approx(server_side[1], abs=5)
    assert server_queue_ms({"total_duration": 5_000_000, "eval_duration": 2_000_000}) == 3.0
    assert server_queue_ms({}) == 0.0


def test_streaming_answer_for_other_clients(prompt: str) -> None:
    with FakeOllama(Script.from_items([{"kind": "decision", "reply": "{}"}])) as fake:
        r = httpx.post(
            f"{fake.url}/api/chat", json={"model": "qwen3.5:4b", "messages": user(prompt)}
        )
    chunks = [c for c in r.text.splitlines() if c]
    assert len(chunks) == 2 and '"done": true' in chunks[1]


# -- scripts and replay --------------------------------------------------------------------


def test_sequences_advance_per_key_and_wrap() -> None:
    s = Script.from_items(
        [
            {"instruction": SIT, "reply": "a"},
            {"instruction": "take me somewhere i can SIT and relax!", "reply": "b"},
            {"kind": "decision", "reply": "other"},
            {"confirm_node": 9, "reply": "c9"},
        ]
    )
    from sasctl.contract import build_manifest
    from sasctl.env import Pose, default_env

    aff = build_manifest(default_env())
    p = decision_prompt(SIT, aff, Pose(0, 0, 0))
    got = [s.answer(p) for _ in range(3)]
    assert [e.reply for e in got if e] == ["a", "b", "a"]
    other = s.answer(decision_prompt("go to the moon", aff, Pose(0, 0, 0)))
    assert other is not None and other.reply == "other"
    c = s.answer(confirmation_prompt(aff, 9, "landmark", ["radiator_main"]))
    assert c is not None and c.reply == "c9"
    assert s.answer(confirmation_prompt(aff, 5, "landmark", ["lab_cb204"])) is None


def test_prompt_hash_key_wins(prompt: str) -> None:
    s = Script.from_items(
        [
            {"instruction": SIT, "reply": "by-instruction"},
            {"prompt_sha256": prompt_sha256(prompt), "reply": "by-hash"},
        ]
    )
    e = s.answer(prompt)
    assert e is not None and e.reply == "by-hash"


@pytest.mark.parametrize(
    ("line", "where"),
    [
        ("{not json", "bad.jsonl:2: not valid JSON"),
        ("[1, 2]", "bad.jsonl:2: each line must be a JSON object"),
        ('{"reply": "x"}', "bad.jsonl:2: key: needs one of"),
        ('{"instruction": "x", "reply": 5}', "bad.jsonl:2: reply: must be a string"),
        ('{"instruction": "x", "delay_s": -1}', "bad.jsonl:2: delay_s:"),
        ('{"instruction": "x", "status": 99}', "bad.jsonl:2: status:"),
    ],
)
def test_bad_replay_files_name_file_line_and_field(tmp_path: Path, line: str, where: str) -> None:
    f = tmp_path / "bad.jsonl"
    f.write_text('{"instruction": "ok", "reply": "{}"}\n' + line + "\n")
    before = f.read_bytes()
    with pytest.raises(VlmError) as err:
        Script.load(f)
    assert str(err.value).startswith(str(tmp_path / where.split(":")[0]))
    assert where.split(":", 1)[1] in str(err.value)
    assert f.read_bytes() == before


def test_replay_backend_answers_and_fails_clearly(prompt: str) -> None:
    r = ReplayBackend.from_file(FIXTURES / "vlm" / "sit_and_relax.jsonl")
    first = r.chat(user(prompt), [], OPTIONS)
    assert '"node_id": 9' in first.text and first.model.startswith("replay:")
    with pytest.raises(VlmError, match="no recorded reply for instruction 'go to the moon'"):
        from sasctl.contract import build_manifest
        from sasctl.env import Pose, default_env

        r.chat(
            user(decision_prompt("go to the moon", build_manifest(default_env()), Pose(0, 0, 0))),
            [],
            OPTIONS,
        )
    with pytest.raises(VlmError, match="replay file not found"):
        ReplayBackend.from_file(Path("/nonexistent/replies.jsonl"))


def test_vlm_fixtures_are_up_to_date() -> None:
    for name, build in make_vlm_fixtures.FILES.items():
        assert (FIXTURES / "vlm" / name).read_text() == make_vlm_fixtures.render(build())


# -- limiter and --vlm specs ----------------------------------------------------------------


class Gate:
    """A backend that blocks until released and counts how many calls are inside it."""

    model = "gate"

    def __init__(self) -> None:
        self.release = threading.Event()
        self.entered = threading.Event()
        self.inside = 0
        self.max_inside = 0
        self.lock = threading.Lock()

    def chat(
        self,
        messages: list[dict[str, Any]],
        images: list[bytes],
        options: dict[str, Any],
        schema: object = None,
    ) -> VlmReply:
        with self.lock:
            self.inside += 1
            self.max_inside = max(self.max_inside, self.inside)
        self.entered.set()
        self.release.wait(10)
        with self.lock:
            self.inside -= 1
        return VlmReply("{}", "gate", queue_ms=1.5)


@pytest.mark.parametrize("limit", [1, 2])
def test_concurrency_limit_and_measured_wait(limit: int) -> None:
    gate = Gate()
    limited = LimitedBackend(gate, limit)
    out: list[VlmReply] = []
    first = threading.Thread(target=lambda: out.append(limited.chat([], [], {})))
    first.start()
    assert gate.entered.wait(10)
    second = threading.Thread(target=lambda: out.append(limited.chat([], [], {})))
    second.start()
    if limit == 2:
        deadline = threading.Event()
        while gate.max_inside < 2 and not deadline.wait(0.01):
            pass
    else:
        second.join(0.2)  # give it the chance to (wrongly) enter
    gate.release.set()
    first.join()
    second.join()
    assert gate.max_inside == limit
    assert all(r.timing["queue_server_ms"] == 1.5 for r in out)
    assert all(r.queue_ms == pytest.approx(r.timing["queue_local_ms"] + 1.5, abs=0.01) for r in out)
    if limit == 1:
        assert max(r.timing["queue_local_ms"] for r in out) >= 150  # waited the 0.2 s join


def test_vlm_specs() -> None:
    assert parse_ollama("ollama://localhost:11434/qwen3.5:4b") == (
        "http://localhost:11434",
        "qwen3.5:4b",
    )
    assert parse_ollama("ollama://gpu-box/hf.co/org/model:Q4") == (
        "http://gpu-box:11434",
        "hf.co/org/model:Q4",
    )
    assert open_vlm("none") is None
    assert parse_ollama("openai://gpu-box/m", 8000) == ("http://gpu-box:8000", "m")
    bad_specs = (
        "ollama://localhost:11434",
        "ollama://:80/m",
        "openai://x",
        "gpt://x/m",
        "ollama://h:port/m",
    )
    for bad in bad_specs:
        with pytest.raises(UsageError):
            open_vlm(bad, preflight=False)
    with pytest.raises(UsageError, match="--vlm-concurrency 0"):
        open_vlm("none", concurrency=0)
    setup = open_vlm(f"replay:{FIXTURES / 'vlm' / 'sit_and_relax.jsonl'}", concurrency=2)
    assert setup is not None and setup.backend.limit == 2
    assert setup.provenance["vlm_model"].startswith("replay:")


def test_vlm_check_reports_what_the_endpoint_said() -> None:
    from tests.conftest import run_cli

    with FakeOllama(Script.from_items([{"kind": "decision", "reply": "{}"}])) as fake:
        ok = run_cli("vlm", "check", fake.spec(), "--format", "json")
        missing = run_cli("vlm", "check", fake.spec("llava:7b"))
    assert ok.returncode == 0, ok.stderr
    doc = __import__("json").loads(ok.stdout)
    assert doc["ollama_version"] == "0.12.3-fake" and doc["vlm_model"] == "qwen3.5:4b"
    assert missing.returncode == 3 and "'llava:7b' is not pulled" in missing.stderr
