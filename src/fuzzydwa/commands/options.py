"""What the commands' help shares: examples, the robot presets, the reference kinds.

Lists that come from a registry (robot presets, source kinds) are generated from it, so a new
preset or source kind appears in every ``--help`` that names them.
"""

from __future__ import annotations

from collections.abc import Callable

import click

from fuzzydwa.config import ROBOT_PRESETS

__all__ = ["examples", "robot_help", "REALISM_HELP", "HelpCommand", "REFERENCE_KINDS"]


def examples(*lines: str) -> str:
    """A command's epilog: ``Examples:`` and ``lines`` as written (click does not rewrap)."""
    return "\b\nExamples:\n" + "\n".join(f"  {line}" for line in lines)


def robot_help(replaces: str = "the scenario's whole robot: nothing of the file's robot "
                                "section or a source's radius_m is kept") -> str:
    """The help of ``--robot NAME``, naming every robot preset."""
    return f"Robot preset ({', '.join(ROBOT_PRESETS)}) replacing {replaces}."


REALISM_HELP = ("What the robot knows and how its base moves: ideal, typical or harsh, or a "
                "YAML mapping over a preset, e.g. '{preset: typical, latency_s: 0.15}' "
                "(docs/design.md, Realism).")
"""The help of ``--realism``."""

REFERENCE_KINDS = "REFERENCE_KINDS"
"""A word in a command's help that :class:`HelpCommand` replaces by the reference forms of
every registered source kind (:func:`fuzzydwa.scenario.sources.reference_forms`)."""


def _reference_kinds() -> str:
    from fuzzydwa.scenario.sources import reference_forms

    return ", ".join(reference_forms())


_FILLERS: dict[str, Callable[[], str]] = {REFERENCE_KINDS: _reference_kinds}


class HelpCommand(click.Command):
    """A command whose help names registry contents, looked up only when help is shown.

    The registries are filled by importing their modules, which ``fuzzydwa --help`` and every
    other command should not pay for.
    """

    def format_help_text(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The help text with each filler word replaced (see :data:`REFERENCE_KINDS`)."""
        text = self.help or ""
        for word, fill in _FILLERS.items():
            if word in text:
                text = text.replace(word, fill())
        original = self.help
        self.help = text
        try:
            super().format_help_text(ctx, formatter)
        finally:
            self.help = original
