"""Errors that carry a place, so the CLI can print one clear line and exit non-zero."""

from __future__ import annotations

__all__ = ["FuzzyDWAError", "MapError", "ScenarioError", "PlannerError", "ConfigError"]


class FuzzyDWAError(Exception):
    """Base class: a problem in the user's input, reported as ``where: what``."""

    def __init__(self, message: str, where: str | None = None) -> None:
        self.message = message
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)


class ConfigError(FuzzyDWAError, ValueError):
    """A configuration value is out of range, NaN or inconsistent.

    Attributes:
        field: the offending field's name, when one field is to blame.
    """

    def __init__(self, message: str, where: str | None = None, field: str | None = None
                 ) -> None:
        super().__init__(message, where)
        self.field = field


class MapError(FuzzyDWAError):
    """A map file is missing or malformed."""


class ScenarioError(FuzzyDWAError):
    """A scenario file is malformed or geometrically invalid (start inside an obstacle, ...)."""


class PlannerError(FuzzyDWAError):
    """An unknown planner name or invalid planner parameters."""
