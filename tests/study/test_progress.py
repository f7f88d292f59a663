"""The one progress bar: counts what ended how, for compare and bench alike."""

from __future__ import annotations

from fuzzydwa.study.progress import Progress
from fuzzydwa.study.records import RunRecord


def _record(status: str) -> RunRecord:
    return RunRecord("c", "s", "random", "h", "w", "dwa", "dwa", {}, "p", 0, status,
                     "reached" if status == "ok" else None, {}, None, None, 0.0, "test", "0")


def test_the_bar_counts_ok_and_errors_after_what_was_already_done(capsys):
    with Progress(True, "tiny", 4, done=1) as bar:
        bar.running("dwa seed 1")
        bar.finished(_record("ok"))
        bar.finished(_record("error"))
    err = capsys.readouterr().err
    assert (bar.ok, bar.errors) == (1, 1)
    assert "tiny" in err and "3/4" in err and "ok 1" in err and "errors 1" in err


def test_a_disabled_bar_prints_nothing_and_still_counts(capsys):
    with Progress(False, "tiny", 1) as bar:
        bar.running("dwa seed 0")
        bar.finished(_record("ok"))
    assert bar.ok == 1 and capsys.readouterr().err == ""
