"""Every shell line and Python block of the README's Usage, Gymnasium, Tuning and Library
sections runs, as written, on a fresh copy of the checkout with ``../shared`` beside it.

Each ``fuzzydwa`` line runs through the CLI's entry point (:func:`_run`), each Python block as a
script, in the copy's root.

The lines are read from the README when the test runs, so a changed README is tested as it is.
What is not run as written is listed here, each with its reason, and is still checked:

* :data:`PLACEHOLDERS`: lines naming something a reader brings (a Dask scheduler's ``HOST``,
  a campaign of their own). Their arguments are parsed by the CLI (every option exists and
  takes its value), nothing runs.
* ``pip install 'fuzzydwa[...]'``: not run (no network in a test); every extra it names must be
  declared by the installed package and its modules must import.
* :data:`REDUCED`: options changed so that the test stays short (fewer seeds or trials). The
  line as written is parsed by the CLI first, then the reduced line runs.
* :data:`SHRUNK`: campaign files that hold hours of runs. Each is loaded and validated as
  committed, then replaced in the copy by its first source, world and seed (time limit at most
  20 s), and the README's line runs on that.

Lines run in README order, so a line that needs an earlier one's output (``--resume``,
``report``, ``--controller out/tune-barn/best.yaml``) finds it.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import traceback
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
SHARED = REPO.parent / "shared"
SECTIONS = ("Usage", "Gymnasium and Foxglove", "Tuning", "Library use")
"""The README sections whose code must run (headings, any level)."""

PLACEHOLDERS: dict[str, str] = {
    "HOST": "the address of the reader's Dask scheduler (no cluster in a test)",
}
"""A line holding one of these words is parsed, not run; the reason is the value."""

REDUCED: tuple[tuple[str, str | Callable[[re.Match[str]], str], str], ...] = (
    (r"(fuzzydwa compare .*--seeds )\S+", r"\g<1>1", "one seed per comparison, not 3 to 20"),
    (r"^(fuzzydwa compare (?!.*--seeds)\S+)", r"\g<1> --seeds 1",
     "one seed, not the default 20 of the paper's scenarios"),
    (r"(fuzzydwa tune .*--trials )(\d+)", lambda m: f"{m.group(1)}{max(1, int(m.group(2)) // 50)}",
     "a fiftieth of the trials: 2 for 100, and 3 for the resume line's 150"),
)
"""``(pattern, replacement, why)`` applied to each line before it runs (the line as written is
parsed first). Only the counts of seeds and trials change."""

SHRUNK: dict[str, str] = {
    "examples/campaigns/dynamic.yaml": "hundreds of runs with lidars and trackers",
    "examples/campaigns/tune-barn.yaml": "75 BARN worlds per trial",
    "examples/campaigns/tune-barn-holdout.yaml": "75 BARN worlds per controller",
}
"""Campaign files replaced in the copy by their first source, world and seed (see above)."""

def _sections(text: str) -> list[tuple[str, str]]:
    """``(section, code block)`` of every fenced ``sh`` or ``python`` block in :data:`SECTIONS`.

    A block belongs to the nearest heading above it that names one of the sections, until a
    heading of the same or a higher level that does not.
    """
    out: list[tuple[str, str]] = []
    current: tuple[str, int] | None = None
    for m in re.finditer(r"^(#+) ([^\n]+)$|^```(sh|python)\n(.*?)^```$", text, re.M | re.S):
        if m.group(1):
            level, title = len(m.group(1)), m.group(2).strip()
            name = next((s for s in SECTIONS if title == s), None)
            if name is not None:
                current = (name, level)
            elif current is not None and level <= current[1]:
                current = None
        elif current is not None:
            out.append((f"{m.group(3)}:{current[0]}", m.group(4)))
    return out


def _shell_lines(block: str) -> list[str]:
    """The commands of a shell block: continuations joined, comments and blanks left out."""
    joined = re.sub(r"\\\n\s*", "", block)
    return [ln.strip() for ln in joined.splitlines() if ln.strip() and
            not ln.strip().startswith("#")]


def _steps() -> list[tuple[str, str, str]]:
    """``(kind, section, code)`` in README order; kind is ``sh`` or ``python``."""
    steps = []
    for tag, block in _sections(README.read_text(encoding="utf-8")):
        kind, section = tag.split(":", 1)
        if kind == "python":
            steps.append(("python", section, block))
        else:
            steps += [("sh", section, line) for line in _shell_lines(block)]
    return steps


STEPS = _steps()


def _arguments(line: str) -> list[str]:
    """The words of a ``fuzzydwa`` line, without a trailing comment."""
    words = shlex.split(line, comments=True)
    assert words and words[0] == "fuzzydwa", line
    return words[1:]


def _parse(args: list[str]) -> None:
    """Parse ``fuzzydwa ARGS`` as the CLI would, down to the last subcommand; run nothing."""
    import click

    from fuzzydwa.cli import cli

    def rest(ctx: click.Context) -> list[str]:  # what a group leaves to its subcommand
        return [*getattr(ctx, "_protected_args", []), *ctx.args]

    cmd: click.Command = cli
    ctx = cmd.make_context("fuzzydwa", list(args))
    left = rest(ctx)
    while isinstance(cmd, click.Group) and left:
        sub = cmd.get_command(ctx, left[0])
        assert sub is not None, f"no command {left[0]!r}"
        ctx = sub.make_context(left[0], left[1:], parent=ctx)
        cmd, left = sub, rest(ctx)
    assert not left, f"arguments left over: {left}"


def _reduce(line: str) -> str:
    for pattern, repl, _ in REDUCED:
        line = re.sub(pattern, repl, line)
    return line


def _shrink(path: Path) -> None:
    """``path``'s campaign validated as it is, then cut to its first source, world and seed."""
    from fuzzydwa.bench.spec import load_campaign_file
    from fuzzydwa.scenario.selection import expand_selection

    load_campaign_file(path)  # the committed file must be valid
    data = yaml.safe_load(path.read_text())
    first = lambda sel: expand_selection(sel, allow_all=False)[:1]  # noqa: E731
    data["seeds"] = first(data.get("seeds", [0]))
    source = dict(data["sources"][0])
    for key in ("worlds", "seeds"):
        if key in source and source[key] != "all":
            source[key] = first(source[key])
    for key in ("refs", "maps"):
        if key in source:
            source[key] = source[key][:1]
    source["time_limit_s"] = min(20, source.get("time_limit_s", 20))
    data["sources"] = [source]
    path.write_text(yaml.safe_dump(data, sort_keys=False))


@pytest.fixture(scope="module")
def checkout(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh copy of the checkout's tracked files, with ``shared`` beside it."""
    if not SHARED.is_dir():
        pytest.skip(f"the shared data is not beside the checkout ({SHARED})")
    base = tmp_path_factory.mktemp("readme")
    root = base / "checkout"
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True,
                            check=False)
    files = [f for f in listed.stdout.decode().split("\0") if f] if listed.returncode == 0 \
        else [str(p.relative_to(REPO)) for d in ("examples", "docs") for p in
              (REPO / d).rglob("*") if p.is_file()] + ["README.md"]
    for rel in files:
        if (REPO / rel).is_file():
            (root / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / rel, root / rel)
    (base / "shared").symlink_to(SHARED.resolve(), target_is_directory=True)
    for rel in SHRUNK:
        _shrink(root / rel)
    return root


def _shell_words(line: str) -> tuple[list[str], str | None]:
    """A ``fuzzydwa`` line's arguments and the file its output is redirected to (``> FILE``)."""
    words = _arguments(line)
    if ">" in words:
        i = words.index(">")
        return words[:i], words[i + 1]
    return words, None


def _run(line: str, cwd: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``line`` through the CLI's entry point in this process, in ``cwd``.

    In this process rather than a shell so the package is imported once for all lines (a
    process start costs more than many of the lines); the words are split as a shell splits
    them and ``> FILE`` writes the output to FILE.
    """
    from fuzzydwa.cli import cli

    args, target = _shell_words(line)
    monkeypatch.chdir(cwd)
    res = CliRunner().invoke(cli, args, env={"COLUMNS": "120"})
    detail = "".join(traceback.format_exception(res.exception)) if res.exception and \
        not isinstance(res.exception, SystemExit) else ""
    assert res.exit_code == 0, (f"exit {res.exit_code}\n--- stdout\n{res.stdout[-3000:]}"
                                f"\n--- stderr\n{res.stderr[-3000:]}{detail}")
    if target is not None:
        (cwd / target).write_text(res.stdout)


def test_the_sections_have_code():
    kinds = {(kind, section) for kind, section, _ in STEPS}
    for section in SECTIONS:
        assert any(s == section for _, s in kinds), f"no code in the README's {section}"
    assert ("python", "Library use") in kinds and ("python", "Gymnasium and Foxglove") in kinds
    assert len([s for s in STEPS if s[0] == "sh"]) >= 30


def test_placeholders_and_reductions_apply_to_lines_that_exist():
    lines = [code for kind, _, code in STEPS if kind == "sh"]
    for word in PLACEHOLDERS:
        assert any(word in ln for ln in lines), f"placeholder {word!r} is in no README line"
    for pattern, _, why in REDUCED:
        assert any(re.search(pattern, ln) for ln in lines), f"reduction '{why}' matches nothing"
    for rel in SHRUNK:
        assert any(rel in ln for ln in lines), f"{rel} is in no README line"


def _id(i: int, step: tuple[str, str, str]) -> str:
    kind, section, code = step
    words = code.split()
    what = words[1] if kind == "sh" and len(words) > 1 else kind
    return f"{i:02d}-{section.split()[0].lower()}-{what}"


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "section", "code"), STEPS,
                         ids=[_id(i, step) for i, step in enumerate(STEPS)])
def test_readme_code_runs(checkout, monkeypatch, kind, section, code):
    if kind == "python":
        monkeypatch.chdir(checkout)
        exec(compile(code, f"README.md ({section})", "exec"), {"__name__": "__main__"})  # noqa: S102
        return
    if code.startswith("pip install"):
        extras = re.findall(r"\[([^\]]+)\]", code)
        assert extras, code
        declared = set(metadata.metadata("fuzzydwa").get_all("Provides-Extra") or [])
        modules = {"gym": "gymnasium", "mcap": "mcap", "tune": "optuna", "cluster": "distributed"}
        for extra in extras[0].split(","):
            assert extra in declared, f"the README installs [{extra}], which is not declared"
            __import__(modules[extra])
        return
    _parse(_shell_words(code)[0])  # the line as written: every option exists and takes its value
    if any(word in code for word in PLACEHOLDERS):
        return  # listed in PLACEHOLDERS: parsed, not run
    _run(_reduce(code), checkout, monkeypatch)
