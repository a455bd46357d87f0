"""JSON-ready values: numpy arrays and scalars as lists and Python numbers.

The one conversion for every JSON the package writes: the nodes' status lines (as
``json.dumps(..., default=jsonable)``), the shipped bags' ``scene.json`` and ``tref6-demo``'s
summary.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["jsonable"]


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
