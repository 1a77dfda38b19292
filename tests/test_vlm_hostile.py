"""The VLM client and the audit writer against a hostile loopback Ollama (tests/hostile_ollama.py).

`--vlm-timeout` is a deadline for the whole call: a server that trickles, stalls or streams
forever costs at most that long, and the decision is logged as `escalated`/`vlm_failed`. Every
reply, however large, deep or absurd, ends in a written record and a shutdown record.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

from sasctl.audit.validate import validate_paths
from sasctl.navigate.session import RunOptions, run_session
from sasctl.vlm.errors import VlmError
from sasctl.vlm.ollama import OllamaBackend
from tests.hostile_ollama import MODEL, HostileOllama

SIT = "Take me somewhere I can sit and relax"  # escalates: no digest, no deterministic match
DEADLINE_S = 1.0
# How far past the deadline a call may end: the worker thread is joined with the deadline,
# so this is scheduling slack on a loaded 2-core machine, not a speed claim.
SLACK_S = 2.0


def _run(spec: str, logs: Path) -> tuple[list[dict[str, Any]], float]:
    t0 = time.monotonic()
    run_session(
        RunOptions(platform_id="t", logs_dir=logs, vlm=spec, vlm_timeout_s=DEADLINE_S),
        [SIT],
    )
    elapsed = time.monotonic() - t0
    (log,) = logs.glob("audit_*.jsonl")
    return [json.loads(x) for x in log.read_text().splitlines()], elapsed


@pytest.mark.parametrize("mode", ["slow_body", "slow_headers", "stalled", "endless"])
def test_the_deadline_covers_the_whole_call(mode: str) -> None:
    with HostileOllama(mode) as h:
        client = OllamaBackend(h.url, MODEL, timeout_s=DEADLINE_S)
        t0 = time.monotonic()
        with pytest.raises(VlmError, match="within 1 s"):
            client.chat([{"role": "user", "content": "which node?"}], [], {})
        assert time.monotonic() - t0 < DEADLINE_S + SLACK_S


@pytest.mark.parametrize(
    ("mode", "why"),
    [
        ("stalled", "did not answer within"),
        ("endless", "did not answer within"),
        ("huge", "more than 16 MiB"),
        ("deep_body", "not JSON"),
        ("malformed", "not JSON"),
    ],
)
def test_a_failed_call_is_a_vlm_failed_record(mode: str, why: str, tmp_path: Path) -> None:
    with HostileOllama(mode) as h:
        recs, elapsed = _run(h.spec, tmp_path)
    kinds = [r["_type"] for r in recs]
    assert kinds == ["session_start", "navigator_startup", "decision", "shutdown"]
    d = recs[2]
    assert (d["resolution_method"], d["nav_outcome"], d["node_id"]) == (
        "escalated",
        "vlm_failed",
        None,
    )
    assert why in json.dumps(d["vlm_response"])
    assert elapsed < 2 * (DEADLINE_S + SLACK_S)  # one decision call; no confirmation follows
    assert validate_paths([tmp_path]).valid


def test_a_huge_reply_is_parsed_and_kept_capped_with_size_and_md5(tmp_path: Path) -> None:
    with HostileOllama("big_reply") as h:
        recs, _ = _run(h.spec, tmp_path)
    d = recs[2]
    vr = d["vlm_response"]
    assert d["nav_outcome"] == "vlm_failed" and vr["parse_status"] == "too_long"
    assert len(vr["raw_reply"]) == 4096 and vr["raw_reply_truncated"] is True
    assert vr["raw_reply_chars"] > 2_000_000 and len(vr["raw_reply_md5"]) == 32
    (log,) = tmp_path.glob("audit_*.jsonl")
    assert log.stat().st_size < 64_000  # not the 2 MB the model sent
    assert validate_paths([tmp_path]).valid


def test_deep_content_is_no_json_not_a_recursion_error(tmp_path: Path) -> None:
    with HostileOllama("deep_content") as h:
        recs, _ = _run(h.spec, tmp_path)
    d = recs[2]
    assert d["nav_outcome"] == "vlm_failed" and d["vlm_response"]["parse_status"] == "too_long"
    assert recs[-1]["_type"] == "shutdown"


def test_an_absurd_eval_count_is_flagged_not_fatal(tmp_path: Path) -> None:
    with HostileOllama("eval_count") as h:
        recs, _ = _run(h.spec, tmp_path)
    d = recs[2]
    # The robot moved to node 9: its record is written, with the value it cannot carry
    # stringified and named.
    assert d["resolution_method"] == "L3b_vlm" and d["node_id"] == 9
    assert d["vlm_response"]["eval_count"] == str(10**30)
    assert "/vlm_response/eval_count" in d["_unrepresentable"]
    assert recs[-1]["_type"] == "shutdown"
    assert validate_paths([tmp_path]).valid


def test_a_good_server_still_works(tmp_path: Path) -> None:
    with HostileOllama("ok") as h:
        recs, _ = _run(h.spec, tmp_path)
        assert h.chats == 2  # the decision and the arrival confirmation
    assert recs[2]["node_id"] == 9 and "_unrepresentable" not in recs[2]
