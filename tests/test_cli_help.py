"""Help that a newcomer can act on: examples, whole summaries, lists from the registries; Ctrl-C."""

from __future__ import annotations

import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from fuzzydwa.cli import cli
from fuzzydwa.config import ROBOT_PRESETS
from fuzzydwa.scenario.build import REFERENCES


def _commands(group: click.Group = cli, prefix: tuple[str, ...] = ()):
    """Every command and subcommand with its path of names."""
    ctx = click.Context(group)
    for name in group.list_commands(ctx):
        cmd = group.get_command(ctx, name)
        assert cmd is not None
        yield (*prefix, name), cmd
        if isinstance(cmd, click.Group):
            yield from _commands(cmd, (*prefix, name))


COMMANDS = list(_commands())


def _help(*path: str) -> str:
    res = CliRunner().invoke(cli, [*path, "--help"], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    return res.output


def _parses(words: list[str]) -> None:
    """``fuzzydwa WORDS`` parses down to its last subcommand (nothing runs)."""
    def rest(ctx: click.Context) -> list[str]:
        return [*getattr(ctx, "_protected_args", []), *ctx.args]

    cmd: click.Command = cli
    ctx = cli.make_context("fuzzydwa", list(words))
    left = rest(ctx)
    while isinstance(cmd, click.Group) and left:
        sub = cmd.get_command(ctx, left[0])
        assert sub is not None, words
        ctx = sub.make_context(left[0], left[1:], parent=ctx)
        cmd, left = sub, rest(ctx)
    assert not left, words


def test_there_are_commands():
    names = {" ".join(p) for p, _ in COMMANDS}
    assert {"run", "compare", "bench", "report", "plan", "new world", "schema"} <= names


def _examples(text: str) -> list[list[str]]:
    """The words of each example of a help text (a line ending in ``\\`` goes on)."""
    lines = [ln.strip() for ln in text.split("Examples:", 1)[1].splitlines() if ln.strip()]
    out: list[list[str]] = []
    pending = ""
    for line in lines:
        pending += line
        if pending.endswith("\\"):
            pending = pending[:-1] + " "
            continue
        words = shlex.split(pending.split(" > ")[0], comments=True)
        pending = ""
        assert words[0] == "fuzzydwa", line
        out.append(words[1:])
    return out


@pytest.mark.parametrize("path", [(), *[p for p, _ in COMMANDS]], ids=lambda p: " ".join(p))
def test_every_help_ends_with_examples_that_parse(path):
    text = _help(*path)
    assert "Examples:" in text
    examples = _examples(text)
    assert examples, text
    for words in examples:
        if words[:1] != ["COMMAND"]:
            _parses(words)  # every option exists and takes its value
    if path:  # a command's examples show that command
        assert any(words[:len(path)] == list(path) for words in examples), examples


def test_top_level_summaries_are_whole():
    res = CliRunner().invoke(cli, ["--help"], env={"COLUMNS": "80"})
    assert res.exit_code == 0
    listing = " ".join(res.output.split("Commands:", 1)[1].split("Examples:")[0].split())
    assert "…" not in listing and "..." not in listing
    for path, cmd in COMMANDS:
        if len(path) == 1:
            summary = cmd.get_short_help_str(limit=10_000)
            assert " ".join(summary.split()) in listing, path


@pytest.mark.parametrize("command", ["run", "compare"])
def test_robot_help_names_every_preset(command):
    text = " ".join(_help(command).split())
    listed = text.split("Robot preset (", 1)[1].split(")", 1)[0]
    assert listed.split(", ") == list(ROBOT_PRESETS)


@pytest.mark.parametrize("command", ["run", "compare"])
def test_scenario_help_names_every_reference_kind(command):
    text = " ".join(_help(command).split())
    for kind in REFERENCES.names():
        assert f"{kind}:" in text, kind
    assert "REFERENCE_KINDS" not in text


def test_ctrl_c_gives_the_resume_line_and_130(monkeypatch, tmp_path):
    import fuzzydwa.bench.runner as runner

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_campaign", interrupted)
    campaign = Path(__file__).resolve().parents[1] / "examples" / "campaigns" / "smoke.yaml"
    db = tmp_path / "r.sqlite"
    res = CliRunner().invoke(cli, ["bench", str(campaign), "--db", str(db), "--workers", "1"])
    assert res.exit_code == 130, res.output
    assert "Aborted" not in res.output
    line = res.stderr.strip().splitlines()[-1]
    assert line == (f"interrupted; to go on where it stopped: fuzzydwa bench {campaign} --db "
                    f"{db} --workers 1 --resume")


def test_ctrl_c_without_resume_is_one_line_and_130(monkeypatch):
    import fuzzydwa.study.run as run

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(run, "run_episode", interrupted)
    res = CliRunner().invoke(cli, ["run", "trap-c"])
    assert res.exit_code == 130
    assert res.stderr.strip() == "interrupted"


CAMPAIGN = """\
name: long
seeds: 20
planners: [dwa, fuzzy-dwa]
sources:
  - {type: random, worlds: 10, size_m: [12, 12], density: 0.05, min_separation_m: 6}
"""


@pytest.mark.slow
def test_a_real_sigint_during_bench_then_resume_hint(tmp_path):
    campaign = tmp_path / "long.yaml"
    campaign.write_text(CAMPAIGN)
    db = tmp_path / "long.sqlite"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-c", "from fuzzydwa.cli import main; main()",
                             "bench", str(campaign), "--db", str(db), "--workers", "1",
                             "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    deadline = time.monotonic() + 60
    while not db.exists() and time.monotonic() < deadline:  # started running
        time.sleep(0.2)
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "Aborted" not in err
    assert err.strip().splitlines()[-1].endswith(f"--db {db} --workers 1 --no-progress --resume")
