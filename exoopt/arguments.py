"""Parsing of command-line values: one-line errors that name the value."""

from __future__ import annotations

import argparse
import os
import re
from typing import Any, NoReturn

from exoopt.csvfiles import InputError, parse_number


class Parser(argparse.ArgumentParser):
    """Argument parser whose errors are :class:`InputError` (one line, exit status 2), and
    which reads values such as ``-45,0,90,90,0`` or ``-1,0,0`` as values, not options."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message: str) -> NoReturn:
        raise InputError(message)


def parse_floats(text: str, n: int | None, what: str) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    if n is not None and len(parts) != n:
        raise InputError(f"{what} needs {n} comma-separated numbers, got {len(parts)}: {text!r}")
    return [parse_number(p, what) for p in parts]


def parse_int(text: str, what: str, lo: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise InputError(f"{what} {text!r} is not an integer") from None
    if v < lo:
        raise InputError(f"{what} {v} must be at least {lo}")
    return v


def check_output_path(path: str | None, option: str) -> None:
    """An output file must be a file name in an existing directory (checked before any work)."""
    if path is None:
        return
    if os.path.isdir(path):
        raise InputError(f"{option} {path!r} is a directory, not a file name")
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise InputError(f"{option} {path!r}: directory {d!r} does not exist")
    if not os.access(d, os.W_OK):
        raise InputError(f"{option} {path!r}: directory {d!r} is not writable")
