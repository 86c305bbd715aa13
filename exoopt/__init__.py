"""exoopt: optimal design of wearable shoulder robots."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__: str = version("exoopt")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"
