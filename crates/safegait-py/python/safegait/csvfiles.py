"""Reading the CSV files safegait writes (``plan.csv``, ``trajectory.csv``, ...).

Every file starts with a units line (``# units: t s, cx m, ...``), then a header row and
one row per record; flags are ``true`` / ``false``. :func:`read_csv` returns the columns
as NumPy arrays (numbers as ``float64``, flags as ``bool``, text as ``str``) and
:func:`read_units` the unit of each column.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Union

import numpy as np

PathLike = Union[str, Path]

_UNITS = "# units: "


def _column(values: list[str]) -> np.ndarray:
    if values and all(v in ("true", "false") for v in values):
        return np.array([v == "true" for v in values], dtype=bool)
    try:
        return np.array([float(v) for v in values], dtype=np.float64)
    except ValueError:
        return np.array(values, dtype=str)


def read_csv(path: PathLike) -> dict[str, np.ndarray]:
    """The columns of a safegait CSV file, by name, in file order.

    Comment lines (the units line, any line starting with ``#``) are skipped, so files
    with and without the units line read the same. A column whose every value is
    ``true``/``false`` becomes a ``bool`` array, one whose every value parses as a number
    a ``float64`` array, any other a ``str`` array.
    """
    with open(path, newline="") as f:
        lines = [line for line in f if not line.lstrip().startswith("#")]
    reader = csv.reader(lines)
    header = next(reader, None)
    if header is None:
        raise ValueError(f"{path}: no header row")
    rows = list(reader)
    for k, r in enumerate(rows):
        if len(r) != len(header):
            raise ValueError(
                f"{path}: record {k + 1} has {len(r)} fields, the header {len(header)}"
            )
    return {name: _column([r[i] for r in rows]) for i, name in enumerate(header)}


def read_units(path: PathLike) -> dict[str, str]:
    """The unit of each column from the file's units line (empty when it has none)."""
    with open(path, newline="") as f:
        first = f.readline().strip()
    if not first.startswith(_UNITS):
        return {}
    pairs = (p.rsplit(" ", 1) for p in first[len(_UNITS) :].split(", "))
    return {p[0]: p[1] for p in pairs if len(p) == 2}
