"""Thesis input tables as data: ``derive/data/inputs.toml``, one loader.

The printed inputs (Table 5.1, the printed designs (5.17), (5.18), ...) are stored once, as the
exact decimal strings the thesis prints; derive/ makes them Rationals (exact algebra), numeric/
and the studies floats.  Stdlib only (``tomllib``), read once per process.

- :func:`table` ``(name) -> dict`` (``{"caption", "values"}``; values: a list of decimal
  strings, or a dict of them or of rows (lists), as stored);
- :func:`values` ``(name)``: just the values.
"""

from __future__ import annotations

import functools
import tomllib
from pathlib import Path

from derive.errors import InputError

__all__ = ["DATA_FILE", "table", "values"]

DATA_FILE = Path(__file__).resolve().parent / "data" / "inputs.toml"


@functools.cache
def _tables() -> dict:
    with DATA_FILE.open("rb") as fh:
        data = tomllib.load(fh)
    for name, t in data.items():
        vals = t.get("values")
        items = list(vals.values()) if isinstance(vals, dict) else vals
        if isinstance(vals, dict):  # a row of a table: a list of strings
            items = [x for v in items for x in (v if isinstance(v, list) else [v])]
        if not isinstance(t.get("caption"), str) or not isinstance(vals, dict | list) or not all(
                isinstance(v, str) for v in items):
            raise ValueError(f"{DATA_FILE}: [{name}] needs a caption and decimal-string values")
    return data


def table(name: str) -> dict:
    """The stored table ``name`` (a copy): ``{"caption": str, "values": dict | list}``.

    Parameters
    ----------
    name : str
        The table's key in ``derive/data/inputs.toml`` (``"table_5_1"``, ``"gains_5_18"``, ...).

    Examples
    --------
    >>> table("gains_5_18")["values"]
    ['6.9964', '0.2', '5', '50.3294', '5', '10']
    """
    data = _tables()
    if name not in data:
        raise InputError(f"no thesis input table {name!r} (known: {', '.join(sorted(data))})")
    t = data[name]
    vals = t["values"]
    if isinstance(vals, dict):
        return {"caption": t["caption"],
                "values": {k: list(v) if isinstance(v, list) else v for k, v in vals.items()}}
    return {"caption": t["caption"], "values": list(vals)}


def values(name: str):
    """The values of table ``name``: a dict or list of exact decimal strings.

    Parameters
    ----------
    name : str
        The table's key in ``derive/data/inputs.toml``.
    """
    return table(name)["values"]
