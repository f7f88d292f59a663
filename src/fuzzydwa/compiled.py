"""One compiled loop under several sets of constants: :func:`specialised`."""

from __future__ import annotations

import types
from typing import Any

__all__ = ["specialised"]


def specialised(fn: Any, name: str, **constants: Any) -> Any:
    """A copy of the Python function ``fn`` named ``name``, with ``constants`` among its globals.

    Numba compiles a global as a constant of the compilation, so the copy, jitted, is the same
    loop specialised (``_BRAKING_DISC=True``: the disc's lookups and no acceleration) with
    the branches it does not take compiled away; one definition of the rule serves every
    specialisation. The copy needs a name of its own: numba's on-disk cache names a
    compilation by its qualified name and keys it by bytecode and signature, neither globals
    nor ``parallel`` (two compilations of one function would share, and overwrite, one cache
    entry).

    Without ``constants`` the copy reads ``fn``'s module globals themselves (names the module
    defines after this call included); with them, a copy of those globals taken now, with
    ``constants`` over them. Its defaults are ``fn``'s.
    """
    env = {**fn.__globals__, **constants} if constants else fn.__globals__
    out = types.FunctionType(fn.__code__, env, name, fn.__defaults__)
    out.__qualname__ = name
    return out
