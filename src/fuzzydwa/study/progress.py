"""The one progress display of every study: a rich bar on stderr, or nothing.

It shows the study's name, what runs now (``compare`` runs one at a time; ``bench`` runs many at
once and names none), the bar, runs done of all (those already stored count as done), how many
ended ok and how many raised, the time elapsed and the time left.
"""

from __future__ import annotations

from typing import Any

from fuzzydwa.study.records import RunRecord

__all__ = ["Progress"]


class Progress:
    """A progress bar over a study's runs.

    Use it as a context manager: ``running(label)`` names the run that starts, ``finished(rec)``
    counts one that ended.

    Args:
        enabled: draw it (False: every call does nothing).
        title: the study's name.
        total: runs in the study.
        done: runs already done before (``--resume``), counted as finished.
    """

    def __init__(self, enabled: bool, title: str, total: int, *, done: int = 0) -> None:
        self.enabled = enabled
        self.title = title
        self.total = total
        self.done = done
        self.ok = 0
        self.errors = 0
        self._bar: Any = None
        self._task: Any = None

    def __enter__(self) -> Progress:
        if self.enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress(
                TextColumn("[bold]{task.description}"), TextColumn("{task.fields[now]}"),
                BarColumn(), MofNCompleteColumn(),
                TextColumn("ok {task.fields[ok]}  errors {task.fields[errors]}"),
                TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                console=Console(stderr=True), transient=False)
            self._bar.__enter__()
            self._task = self._bar.add_task(self.title, total=self.total, completed=self.done,
                                            now="", ok=0, errors=0)
        return self

    def running(self, label: str) -> None:
        """Name the run that starts now (``"dwa seed 3"``)."""
        if self._bar is not None:
            self._bar.update(self._task, now=label)

    def finished(self, record: RunRecord) -> None:
        """Count a run that ended."""
        if record.ok:
            self.ok += 1
        else:
            self.errors += 1
        if self._bar is not None:
            self._bar.update(self._task, advance=1, ok=self.ok, errors=self.errors)

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.update(self._task, now="")
            self._bar.__exit__(*exc)
