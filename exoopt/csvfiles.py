"""Reading and writing the CSV files of the command line (degrees at the surface)."""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from exoopt.fileio import atomic_write

Array = NDArray[np.float64]


class InputError(ValueError):
    """Bad user input; the message names the offending value."""


def parse_number(text: str, label: str) -> float:
    """A finite float from ``text``; else `InputError` ``"{label}={text!r} is not ..."``.

    Python's digit separators (``7_1.5``, read by ``float`` as 71.5) are refused: a stray
    ``_`` in a number is a typo, not a thousands mark.
    """
    try:
        if "_" in text:
            raise ValueError(text)
        v = float(text)
    except ValueError:
        raise InputError(f"{label}={text!r} is not a number") from None
    if not math.isfinite(v):
        raise InputError(f"{label}={text} is not finite")
    return v


def read_table(path: str | os.PathLike[str], columns: Sequence[str], what: str) -> Array:
    """Read the named numeric ``columns`` of a CSV file with a header.

    Returns
    -------
    ndarray, shape (rows, len(columns))

    Raises
    ------
    InputError
        Unreadable or empty file, a missing column, a row with more cells than the header,
        a non-numeric, NaN or infinite cell.
    """
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise InputError(f"cannot read {what} file {str(path)!r}: {reason}") from None
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    if not rows:
        raise InputError(f"{what} file {str(path)!r} is empty")
    header = [h.strip().lower() for h in rows[0]]
    idx = []
    for col in columns:
        if col not in header:
            raise InputError(
                f"{what} file {str(path)!r} has no column {col!r} "
                f"(header: {','.join(header)}; need {','.join(columns)})"
            )
        idx.append(header.index(col))
    body = rows[1:]
    if not body:
        raise InputError(f"{what} file {str(path)!r} has a header but no rows")
    out = np.empty((len(body), len(columns)))
    for r, row in enumerate(body):
        line = r + 2
        if len(row) > len(header) and any(c.strip() for c in row[len(header) :]):
            raise InputError(
                f"{what} file {str(path)!r} line {line} has {len(row)} cells; the header names {len(header)}"
            )
        for j, (col, i) in enumerate(zip(columns, idx, strict=True)):
            cell = row[i].strip() if i < len(row) else ""
            out[r, j] = parse_number(cell, f"{what} file {str(path)!r} line {line}: {col}")
    return out


def read_quaternions(path: str | os.PathLike[str], what: str = "samples") -> Array:
    """Quaternions ``(n, 4)`` from a CSV with columns ``w,x,y,z`` (scalar first); zero rows rejected.

    A row of four zeros is refused; any other row is a direction, however small its norm
    (``1e-300,0,0,1e-300`` is normalised, by `exoopt.rotations.normalize_quaternions()`,
    without underflow).
    """
    q = read_table(path, ("w", "x", "y", "z"), what)
    zero = np.flatnonzero(np.all(q == 0.0, axis=1))
    if zero.size:
        raise InputError(f"{what} file {str(path)!r} line {zero[0] + 2}: zero quaternion (0,0,0,0) is not a rotation")
    return q


def write_csv(path: str | os.PathLike[str], header: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
    """Write a CSV atomically (complete file or none)."""
    with atomic_write(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
