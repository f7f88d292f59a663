"""One registry type for the named, extensible parts: planners, critics, policies, sources.

A :class:`Registry` maps names to factories (classes or functions). It refuses duplicate names,
builds a part from validated keyword parameters (an unknown key is an error that names the key,
the part and the closest accepted key), and suggests the closest name for a misspelt one.

Built-in parts are registered by importing the modules that define them. A registry knows those
modules by *name* (``builtin=("fuzzydwa.planning.parts.critics", ...)``) and imports them the first
time it is asked for a name, so the module declaring a contract never imports its
implementations (which import the contract): no import cycle, and importing a contract stays
cheap. Third-party parts register the same way from their own modules.

Written here rather than taken from a library: entry points (``importlib.metadata``) find
plugins but neither validate parameters nor suggest names, and a plugin framework (pluggy,
stevedore) would be a dependency for ~100 lines.
"""

from __future__ import annotations

import importlib
import inspect
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterable, Iterator, Mapping, Sequence
from typing import Any, Generic, TypeVar

from fuzzydwa.errors import FuzzyDWAError
from fuzzydwa.fields import param_problem
from fuzzydwa.names import suggest  # the project's "did you mean", here since parts use it

__all__ = ["Registry", "suggest", "check_keys"]

T = TypeVar("T")

_MEMO_SIZE = 64


def check_keys(keys: Iterable[str], allowed: Sequence[str], what: str, where: str,
               error: type[FuzzyDWAError] = FuzzyDWAError) -> None:
    """Refuse the first key not in ``allowed``.

    The message names the key, ``what`` it was given to, and the closest allowed key (or the
    list of allowed keys).
    """
    for key in keys:
        if key not in allowed:
            hint = suggest(key, allowed) or f" (it takes: {', '.join(sorted(allowed))})"
            raise error(f"{what} has no parameter '{key}'{hint}", where)


class Registry(Generic[T]):
    """Names to factories of one kind of part.

    Args:
        kind: what the parts are, for messages (``"planner"``, ``"critic"``).
        error: the exception type raised for unknown names and bad parameters.
        builtin: modules that register the built-in parts, imported on first lookup.
        fixed: keyword parameters the caller always supplies (``robot``, ``window``), not
            user parameters; they are left out of "it takes" lists.
    """

    def __init__(self, kind: str, *, error: type[FuzzyDWAError] = FuzzyDWAError,
                 builtin: Sequence[str] = (), fixed: Sequence[str] = ()) -> None:
        self.kind = kind
        self.error = error
        self._builtin = tuple(builtin)
        self._loaded = not self._builtin
        self._fixed = tuple(fixed)
        self._items: dict[str, T] = {}
        self._memo: OrderedDict[tuple[Hashable, ...], Any] = OrderedDict()
        self._signatures: dict[str, tuple[T, inspect.Signature]] = {}

    # -- registration -----------------------------------------------------------------------
    def register(self, name: str) -> Callable[[T], T]:
        """Decorator registering a factory under ``name``; a duplicate name is refused."""

        def deco(factory: T) -> T:
            self.add(name, factory)
            return factory

        return deco

    def add(self, name: str, factory: T) -> None:
        """Register ``factory`` under ``name``; a duplicate name is refused."""
        if not isinstance(name, str) or not name:
            raise self.error(f"a {self.kind} name must be a non-empty string, got {name!r}",
                             "registry")
        if name in self._items:
            raise self.error(f"{self.kind} '{name}' is already registered", "registry")
        self._items[name] = factory
        self._forget(name)

    def remove(self, name: str) -> None:
        """Unregister ``name`` (for tests and plugins that replace a part)."""
        self._items.pop(name, None)
        self._forget(name)

    def _forget(self, name: str) -> None:
        for key in [k for k in self._memo if k[0] == name]:
            del self._memo[key]

    # -- lookup -----------------------------------------------------------------------------
    def _load(self) -> None:
        if not self._loaded:
            self._loaded = True
            for module in self._builtin:
                importlib.import_module(module)

    def names(self) -> list[str]:
        """Registered names, sorted."""
        self._load()
        return sorted(self._items)

    def __contains__(self, name: object) -> bool:
        self._load()
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def get(self, name: str, where: str | None = None) -> T:
        """The factory registered under ``name``.

        Raises:
            error: unknown name, with the known ones and the closest.
        """
        self._load()
        try:
            return self._items[name]
        except (KeyError, TypeError):
            raise self.error(f"unknown {self.kind} '{name}' (known: {', '.join(self.names())})"
                             f"{suggest(name, self._items)}", where or self.kind) from None

    def _signature(self, name: str) -> inspect.Signature:
        """The signature of ``name``'s factory, inspected once per factory (every build asks)."""
        factory = self.get(name)
        hit = self._signatures.get(name)
        if hit is None or hit[0] is not factory:
            hit = self._signatures[name] = (factory,
                                            inspect.signature(factory))  # type: ignore[arg-type]
        return hit[1]

    def parameters(self, name: str) -> list[str]:
        """The user parameters the factory of ``name`` takes."""
        sig = self._signature(name)
        return [k for k, p in sig.parameters.items()
                if k not in self._fixed and p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)]

    def required(self, name: str) -> list[str]:
        """The user parameters of ``name`` that have no default."""
        sig = self._signature(name)
        return [k for k in self.parameters(name) if sig.parameters[k].default is sig.empty]

    def memo(self, name: str, *args: Hashable, where: str | None = None) -> Any:
        """``factory(*args)`` of ``name``, built once per ``args`` and kept (the 64 newest).

        For parts built from frozen values that callers ask for again and again (the robot
        model of a :class:`~fuzzydwa.config.RobotConfig`, every planning cycle). What is kept
        belongs to this registry: registering or removing ``name`` forgets it, so a part is
        never one of a factory that is no longer registered.

        Raises:
            error: unknown name.
        """
        key = (name, *args)
        part = self._memo.get(key)
        if part is not None:
            return part
        part = self.get(name, where)(*args)  # type: ignore[operator]
        self._memo[key] = part
        while len(self._memo) > _MEMO_SIZE:
            self._memo.popitem(last=False)
        return part

    def build(self, name: str, params: Mapping[str, Any] | None = None, *,
              where: str | None = None, **fixed: Any) -> Any:
        """Build the part ``name`` from ``params`` (validated keys) and the ``fixed`` ones.

        Raises:
            error: unknown name or parameter, a missing required parameter, a value of another
                type than the factory's parameter declares (:func:`fuzzydwa.fields.
                param_problem`), or a value the factory refuses (its ``TypeError`` or
                ``ValueError`` becomes this registry's error).
        """
        factory = self.get(name, where)
        params = dict(params or {})
        check_keys(params, self.parameters(name), f"{self.kind} '{name}'", where or name,
                   self.error)
        for key in self.required(name):
            if key not in params and key not in fixed:
                raise self.error(f"{self.kind} '{name}' needs parameter '{key}'", where or name)
        problem = param_problem(factory, params)  # type: ignore[arg-type]
        if problem is not None:
            raise self.error(problem.message, where or name)
        try:
            return factory(**fixed, **params)  # type: ignore[operator]
        except (TypeError, ValueError) as exc:
            raise self.error(*_placed(exc, where or name)) from None


def _placed(exc: Exception, where: str) -> tuple[str, str]:
    """``(message, where)`` for an error a factory raised while built at ``where``.

    An error that already names ``where`` (or a place inside it) keeps its own place, so the
    line reads ``fuzzy-dwa: rest_horizon_s must be >= 0``, not ``fuzzy-dwa: fuzzy-dwa: ...``;
    one placed elsewhere is nested under ``where``; any other error is placed at ``where``.
    """
    if isinstance(exc, FuzzyDWAError) and exc.where:
        inner = exc.where
        if inner == where or inner.startswith((f"{where}:", f"{where}.")):
            return exc.message, inner
        return exc.message, f"{where}: {inner}"
    return str(exc), where
