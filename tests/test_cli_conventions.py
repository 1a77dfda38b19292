"""The conventions every command shares (README, "Conventions"): names, streams, stdin, exit
codes, help, progress, and the config file with its precedence flag > env > file > default."""

from __future__ import annotations

import json
import os
import pty
import re
import subprocess
import sys
from pathlib import Path

import pytest

from sasctl import __version__
from sasctl.errors import EXIT_INTERRUPTED, EXIT_INVALID, EXIT_RUNTIME, EXIT_USAGE
from tests.conftest import DATASET, MEMORY, ROOT, run_cli

SESSION_C = DATASET / "session_c" / "audits"


def test_version() -> None:
    r = run_cli("--version")
    assert (r.returncode, r.stdout) == (0, f"sasctl {__version__}\n")


@pytest.mark.parametrize(
    "args",
    [("validate",), ("run",), ("stats", "latency"), ("digest",), ("resolve",), ("replay",),
     ("vlm", "prompt"), ("extract",), ("env", "check"), ()],
)  # fmt: skip
def test_help_has_no_python_metavars(args: tuple[str, ...]) -> None:
    r = run_cli(*args, "--help")
    assert r.returncode == 0
    for python_ish in ("<bool>", "<str>", "<path>", "<list[", "<float>", "<int>", "{"):
        assert python_ish not in r.stdout, (python_ish, r.stdout)


def test_completion_is_offered() -> None:
    assert "--install-completion" in run_cli("--help").stdout


def test_the_exit_code_table_is_the_code_in_use() -> None:
    readme = (ROOT / "README.md").read_text()
    rows = dict(re.findall(r"^  \| (\d+) \| (.+?) \|$", readme, re.M))
    assert set(rows) == {"0", "1", "2", "3", "130"}
    assert (EXIT_INVALID, EXIT_USAGE, EXIT_RUNTIME, EXIT_INTERRUPTED) == (1, 2, 3, 130)
    assert "unreachable" in rows["3"] and "usage" in rows["2"] and "interrupted" in rows["130"]


def test_usage_errors_are_one_line() -> None:
    r = run_cli("validate", "--no-such-flag", str(DATASET))
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: No such option")


@pytest.mark.parametrize("command", ["funnel", "learning", "latency", "tests", "sensitivity"])
def test_stats_shared_options_are_on_every_stats_command(command: str) -> None:
    text = run_cli("stats", command, "--help").stdout
    for opt in ("--scenarios", "--env", "--quiet"):
        assert opt in text
    sides = command in ("latency", "tests")
    assert ("--l3b-session" in text) == sides and ("--l3a-platform" in text) == sides
    own_session = re.search(r"(?<![\w-])--session\b", text) is not None
    assert own_session == (command == "learning")


# -- stdin ---------------------------------------------------------------------------------


def _session_c() -> str:
    return "".join(p.read_text() for p in sorted(SESSION_C.glob("*.jsonl")))


def test_validate_reads_stdin() -> None:
    r = run_cli("validate", "-", "--format", "json", stdin=_session_c())
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["records"]["decision"] == 4


def test_stats_reads_stdin_as_session_stdin() -> None:
    r = run_cli("stats", "fastpath", "-", "--format", "json", stdin=_session_c())
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert {row["session"] for row in rows} >= {"stdin"}


def test_a_bare_pipe_into_resolve_is_file_dash() -> None:
    piped = run_cli("resolve", "--format", "json", stdin="go to cb204\n# note\ngo to node 7\n")
    dash = run_cli(
        "resolve", "--file", "-", "--format", "json", stdin="go to cb204\ngo to node 7\n"
    )
    assert piped.returncode == dash.returncode == 0
    strip = lambda t: [  # noqa: E731
        {k: v for k, v in json.loads(line).items() if k != "resolve_ms"} for line in t.splitlines()
    ]
    assert strip(piped.stdout) == strip(dash.stdout)
    assert [d["node_id"] for d in strip(piped.stdout)] == [5, 7]


# -- old spellings ---------------------------------------------------------------------------


def test_old_option_names_still_work_with_a_warning(tmp_path: Path) -> None:
    new = run_cli("digest", "--memory", str(MEMORY), "--out", str(tmp_path / "a.json"))
    old = run_cli("digest", str(MEMORY), "--out", str(tmp_path / "b.json"))
    assert new.returncode == old.returncode == 0
    assert old.stderr.startswith("warning: digest DIR is deprecated: use digest --memory DIR")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    both = run_cli("stats", "sensitivity", str(DATASET), "--digests", str(MEMORY),
                   "--digest-dir", str(MEMORY))  # fmt: skip
    assert both.returncode == 2 and "only once" in both.stderr


# -- progress --------------------------------------------------------------------------------


def _on_a_terminal(*args: str) -> str:
    """Run sasctl with stdout and stderr on a pseudo-terminal; everything it drew."""
    leader, follower = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-m", "sasctl", *args], stdout=follower, stderr=follower,
        stdin=subprocess.DEVNULL, cwd=ROOT, env={**os.environ, "SASCTL_CONFIG": "none"},
    )  # fmt: skip
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 65536)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    proc.wait(timeout=120)
    os.close(leader)
    return b"".join(chunks).decode("utf-8", errors="replace")


def test_progress_bar_on_a_terminal_only_and_not_with_quiet() -> None:
    shown = _on_a_terminal("validate", str(DATASET))
    assert "validating audit logs" in shown and "files" in shown
    assert "validating audit logs" not in _on_a_terminal("validate", str(DATASET), "-q")
    assert "validating audit logs" not in run_cli("validate", str(DATASET)).stderr  # a pipe


# -- configuration -------------------------------------------------------------------------


def _config(tmp_path: Path, text: str) -> dict[str, str]:
    (tmp_path / "sasctl.toml").write_text(text)
    return {"SASCTL_CONFIG": str(tmp_path / "sasctl.toml")}


def test_config_show_names_the_source_of_each_value(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for k, v in _config(tmp_path, 'vlm_timeout = 60\nenv = "maps/x"\n').items():
        monkeypatch.setenv(k, v)
    monkeypatch.setenv("SASCTL_VLM", "ollama://gpu:11434/qwen3.5:4b")
    doc = json.loads(run_cli("config", "show", "--format", "json").stdout)
    values = doc["values"]
    assert values["vlm_timeout"] == {"value": 60.0, "source": f"file {tmp_path}/sasctl.toml"}
    assert values["env"]["value"] == str(tmp_path / "maps" / "x")  # relative to the file
    assert values["vlm"] == {"value": "ollama://gpu:11434/qwen3.5:4b", "source": "env SASCTL_VLM"}
    assert values["robot_timeout"] == {"value": 5.0, "source": "default"}


def test_precedence_flag_over_env_over_file_over_default(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    tiny = ROOT / "fixtures" / "env" / "tiny"
    for k, v in _config(tmp_path, f'env = "{tiny}"\n').items():
        monkeypatch.setenv(k, v)

    def nodes(*args: str) -> int:
        r = run_cli("env", "check", *args, "--format", "json")
        assert r.returncode == 0, r.stderr
        return int(json.loads(r.stdout)["nodes"])

    assert nodes() == 3  # the file
    monkeypatch.setenv("SASCTL_ENV", str(ROOT / "sasctl" / "env" / "data" / "fiir"))
    assert nodes() == 24  # the environment over the file
    assert nodes("--env", str(tiny)) == 3  # the flag over both


def test_a_bad_value_from_the_config_names_where_it_came_from(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    logs = str(DATASET / "session_a")
    for k, v in _config(tmp_path, "jobs = 0\n").items():
        monkeypatch.setenv(k, v)
    r = run_cli("validate", logs)
    assert r.returncode == EXIT_USAGE
    assert f"error: --jobs (from {tmp_path}/sasctl.toml) 0: give a number" in r.stderr
    monkeypatch.setenv("SASCTL_JOBS", "0")
    assert "error: --jobs (from SASCTL_JOBS) 0:" in run_cli("validate", logs).stderr
    for given in (["-j", "0"], ["--jobs=0"], ["-j0"]):  # typed: the flag alone is named
        assert "error: --jobs 0: give a number" in run_cli("validate", *given, logs).stderr


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("vlm_timout = 3\n", ("sasctl.toml: vlm_timout: unknown key; did you mean vlm_timeout?",)),
        ('vlm_timeout = "soon"\n', ("sasctl.toml: vlm_timeout: expected a number, got 'soon'",)),
        ("vlm = \n", ("sasctl.toml: not valid TOML",)),
        ("[platforms.xplorer-b]\nspeeed = 1\n",
         ("platforms.xplorer-b.speeed: unknown profile key",)),
    ],
)  # fmt: skip
def test_bad_config_is_one_line_naming_file_and_key(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, text: str, needles: tuple[str, ...]
) -> None:
    for k, v in _config(tmp_path, text).items():
        monkeypatch.setenv(k, v)
    r = run_cli("resolve", "go to cb204")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("error: ")
    for n in needles:
        assert n in r.stderr, r.stderr


def test_bad_environment_value_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SASCTL_ROBOT_TIMEOUT", "fast")
    r = run_cli("config", "show")
    assert r.returncode == 2 and "SASCTL_ROBOT_TIMEOUT: expected a number, got 'fast'" in r.stderr


def test_a_platform_profile_sets_run_backend_and_bridge(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens there once closed
    text = f'[platforms.xplorer-b]\nbackend = "bridge"\nbridge_url = "http://127.0.0.1:{port}"\n'
    for k, v in _config(tmp_path, text + "robot_timeout = 0.5\n").items():
        monkeypatch.setenv(k, v)
    r = run_cli("run", "--platform", "xplorer-b", "--logs", str(tmp_path / "logs"),
                stdin="go to cb204\n")  # fmt: skip
    assert r.returncode == 3, r.stderr  # the profile's bridge was tried, and is unreachable
    assert f"robot at http://127.0.0.1:{port}" in r.stderr
    # a flag beats the profile: the simulator runs
    sim = run_cli("run", "--platform", "xplorer-b", "--backend", "sim", "--logs",
                  str(tmp_path / "logs"), stdin="go to cb204\n")  # fmt: skip
    assert sim.returncode == 0, sim.stderr


def test_a_profile_speed_drives_the_simulator_faster(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def nav_s(logs: Path) -> float:
        r = run_cli("run", "--platform", "xplorer-b", "--seed", "3", "--logs", str(logs),
                    "--format", "json", stdin="go to cb204\n")  # fmt: skip
        assert r.returncode == 0, r.stderr
        recs = [json.loads(x) for x in Path(json.loads(r.stdout)["log"]).read_text().splitlines()]
        return float(next(x for x in recs if x["_type"] == "decision")["timing"]["nav_total_s"])

    measured = nav_s(tmp_path / "a")
    for k, v in _config(tmp_path, "[platforms.xplorer-b]\nspeed = 2.0\n").items():
        monkeypatch.setenv(k, v)
    assert nav_s(tmp_path / "b") < measured


def test_an_os_error_without_a_file_name_is_its_own_text_on_one_line(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # polars raises FileNotFoundError etc. with no `filename`, the path at the end of the
    # text; it is neither labelled "output" nor printed over several lines.
    from sasctl.audit import validate as validate_module

    def fail(*_: object, **__: object) -> None:
        raise FileNotFoundError("No such file or directory (os error 2): /x/part.parquet\nmore")

    monkeypatch.setattr(validate_module, "validate_paths", fail)
    r = run_cli("validate", str(SESSION_C))
    assert r.returncode == EXIT_USAGE
    assert r.stderr == "error: No such file or directory (os error 2): /x/part.parquet\n"


def test_a_killed_worker_is_one_line_not_a_traceback(monkeypatch: pytest.MonkeyPatch) -> None:
    from concurrent.futures.process import BrokenProcessPool

    from sasctl.audit import validate as validate_module

    def die(*_: object, **__: object) -> None:
        raise BrokenProcessPool("A process in the process pool was terminated abruptly")

    monkeypatch.setattr(validate_module, "validate_paths", die)
    r = run_cli("validate", str(SESSION_C))
    assert r.returncode == EXIT_RUNTIME and len(r.stderr.splitlines()) == 1
    assert r.stderr.startswith("error: a worker process died (") and "--jobs 1" in r.stderr
