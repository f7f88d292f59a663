"""fuzzydwa: fuzzy Dynamic Window Approach local planning among moving obstacles."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("fuzzydwa")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0"

__all__ = ["__version__"]
