"""JSON-ready values: numpy arrays and scalars as lists and Python numbers.

The one conversion for every JSON the package writes: the nodes' status lines (as
``json.dumps(..., default=jsonable)``), the shipped bags' ``scene.json`` and ``tref6-demo``'s
summary. :func:`plain_numbers` does the same for a text already formatted: numpy 2 prints a
scalar inside a list or tuple as ``np.float64(-0.8)``; status lines show ``-0.8``.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

__all__ = ["jsonable", "plain_numbers"]

_NUMPY_REPR = re.compile(r"\bnp\.(?:float|int|uint|complex|longdouble)\w*\(([^()]*)\)")
_NUMPY_BOOL = re.compile(r"\bnp\.(True|False)_")


def jsonable(value: Any, *, finite: bool = False) -> Any:
    """``value`` with numpy arrays and scalars turned into lists and Python numbers.

    Mappings get string keys; lists and tuples become lists. With ``finite``, NaN and
    infinities become None (strict JSON). Anything else that is not a JSON value is turned
    into a list when it has ``tolist`` and into its ``str`` otherwise.
    """
    if isinstance(value, dict):
        return {str(k): jsonable(v, finite=finite) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v, finite=finite) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist(), finite=finite) if finite else value.tolist()
    if isinstance(value, np.generic):
        return jsonable(value.item(), finite=finite)
    if isinstance(value, float):
        return None if finite and not np.isfinite(value) else value
    if value is None or isinstance(value, str | int):
        return value
    tolist = getattr(value, "tolist", None)
    return jsonable(tolist(), finite=finite) if callable(tolist) else str(value)


def plain_numbers(text: str) -> str:
    """``text`` with numpy scalar reprs (``np.float64(-0.8)``, ``np.True_``) as plain numbers."""
    return _NUMPY_BOOL.sub(r"\1", _NUMPY_REPR.sub(r"\1", text))
