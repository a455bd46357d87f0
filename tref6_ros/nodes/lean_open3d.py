"""Imported first by nodes that use open3d: open3d without its plotly/dash drawing module.

``open3d.visualization`` imports ``draw_plotly`` unconditionally, which loads plotly, dash and
flask: about 20 MB of private memory and 0.6 s of start-up in a node that never draws. Importing
this module before open3d puts a stand-in under that name; calling any of its functions raises
ImportError saying why. Only node processes do this, never the core library (a user's own
process keeps open3d whole).
"""

from __future__ import annotations

import sys
import types
from typing import Any

_NAME = "open3d.visualization.draw_plotly"


def _not_loaded(*args: Any, **kwargs: Any) -> None:
    raise ImportError(f"{_NAME} is not loaded in tref6_ros nodes (see tref6_ros.nodes.lean_open3d)")


if "open3d" not in sys.modules:
    _stand_in = types.ModuleType(_NAME, __doc__)
    _stand_in.get_plotly_fig = _stand_in.draw_plotly = _stand_in.draw_plotly_server = _not_loaded
    sys.modules.setdefault(_NAME, _stand_in)
