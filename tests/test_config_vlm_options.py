"""`vlm_options` as a config key: sasctl.toml / SASCTL_VLM_OPTIONS, flag > env > file, and the
flag's validation with errors naming the file (or variable) and key."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from sasctl.vlm.fake_ollama import FakeOllama
from sasctl.vlm.script import Script
from tests.conftest import FIXTURES, run_cli

SIT = "Take me somewhere I can sit and relax"
SCRIPT = FIXTURES / "vlm" / "sit_and_relax.jsonl"


def _use_config(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, text: str) -> Path:
    path = tmp_path / "sasctl.toml"
    path.write_text(text)
    monkeypatch.setenv("SASCTL_CONFIG", str(path))
    monkeypatch.delenv("SASCTL_VLM_OPTIONS", raising=False)
    return path


def _options_sent(tmp_path: Path, *flags: str) -> dict[str, Any]:
    """The model options the first chat request carried, running one escalating instruction."""
    with FakeOllama(Script.load(SCRIPT)) as fake:
        r = run_cli("run", "--platform", "xplorer-c", "--logs", str(tmp_path / "logs"),
                    "--vlm", fake.spec(), *flags, stdin=SIT + "\n")  # fmt: skip
        chats = fake.chats()
    assert r.returncode == 0, r.stderr
    return dict((chats[0].body or {})["options"])


def test_file_sets_the_options_and_config_show_names_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = _use_config(monkeypatch, tmp_path, 'vlm_options = ["temperature=0", "seed=7"]\n')
    sent = _options_sent(tmp_path)
    assert (sent["temperature"], sent["seed"]) == (0.0, 7)
    doc = json.loads(run_cli("config", "show", "--format", "json").stdout)
    assert doc["values"]["vlm_options"] == {
        "value": ["temperature=0", "seed=7"],
        "source": f"file {path}",
    }


def test_flag_over_env_over_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _use_config(monkeypatch, tmp_path, 'vlm_options = ["temperature=0", "seed=7"]\n')
    monkeypatch.setenv("SASCTL_VLM_OPTIONS", "seed=11, num_ctx=2048")
    sent = _options_sent(tmp_path)
    assert (sent["seed"], sent["num_ctx"]) == (11, 2048)
    assert sent["temperature"] == 0.3  # the env replaces the file's list (§4.3 default back)
    doc = json.loads(run_cli("config", "show", "--format", "json").stdout)
    assert doc["values"]["vlm_options"]["source"] == "env SASCTL_VLM_OPTIONS"
    sent = _options_sent(tmp_path, "--vlm-option", "seed=3")
    assert (sent["seed"], sent["num_ctx"]) == (3, 16384)  # the flag replaces the env's list


@pytest.mark.parametrize(
    ("text", "env", "needle"),
    [
        ('vlm_options = ["tempreature=0"]\n', None,
         "sasctl.toml: vlm_options: tempreature: unknown option; accepted: temperature"),
        ('vlm_options = ["seed=x"]\n', None,
         "sasctl.toml: vlm_options: seed=x: expected an integer"),
        ('vlm_options = "seed=1"\n', None,
         "sasctl.toml: vlm_options: expected a list of strings, got 'seed=1'"),
        ("vlm_options = [1]\n", None, "sasctl.toml: vlm_options: expected a list of strings"),
        ("", "seed=1,temperature", "SASCTL_VLM_OPTIONS: 'temperature': expected KEY=VALUE"),
    ],
)  # fmt: skip
def test_bad_values_are_one_line_naming_where(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, text: str, env: str | None, needle: str
) -> None:
    _use_config(monkeypatch, tmp_path, text)
    if env is not None:
        monkeypatch.setenv("SASCTL_VLM_OPTIONS", env)
    r = run_cli("run", "--platform", "xplorer-c", "--logs", str(tmp_path / "logs"),
                stdin="go to cb204\n")  # fmt: skip
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert needle in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "logs").exists() or not any((tmp_path / "logs").iterdir())


def test_the_flag_still_names_itself(tmp_path: Path) -> None:
    r = run_cli("run", "--platform", "xplorer-c", "--logs", str(tmp_path / "logs"),
                "--vlm-option", "bogus=1", stdin="go to cb204\n")  # fmt: skip
    assert r.returncode == 2 and "--vlm-option bogus: unknown option" in r.stderr, r.stderr
