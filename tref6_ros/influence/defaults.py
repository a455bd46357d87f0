"""The influence core's defaults, read once at import from ``config/influence.yaml``.

That file is their single source (``$TREF6_CONFIG_DIR`` first, see :mod:`tref6_ros.config`):
the default method and parameterization, each method's differentiation, the derivative
options, ``tref6``'s options and ``detect_switches``' search settings.
"""

from __future__ import annotations

from tref6_ros.config import load_yaml

CONFIG = "influence.yaml"
#: Derivative options set in the file; ``accelerations`` and ``differentiation`` default to None.
_DERIVATIVE_KEYS = ("smoothing", "savgol_window", "savgol_order", "window_time", "window_length")


def _section() -> dict:
    """The ``influence`` mapping of the configuration file."""
    data = load_yaml(CONFIG)
    if not isinstance(data.get("influence"), dict):
        raise ValueError(f"{CONFIG}: expected an 'influence' mapping")
    return data["influence"]


_CONFIG = _section()
#: Method of ``infer_influence_point`` and ``infer_segments`` when none is given.
METHOD: str = _CONFIG["method"]
#: Parameterization of every entry point when none is given: "time" or "arc_length".
PARAMETERIZATION: str = _CONFIG["parameterization"]
#: Differentiation of ``tref6``, and of every other method (the published baselines).
TREF6_DIFFERENTIATION: str = _CONFIG["differentiation"]["tref6"]
BASELINE_DIFFERENTIATION: str = _CONFIG["differentiation"]["baselines"]
#: Derivative options of every method (``differentiation`` None: the method's own).
DERIVATIVE_OPTIONS: dict = {
    "accelerations": None,
    "differentiation": None,
    **{key: _CONFIG[key] for key in _DERIVATIVE_KEYS},
}
#: ``tref6``'s method options.
TREF6: dict = dict(_CONFIG["tref6"])
#: Point uncertainty (m) above which an estimate is returned flagged (None or 0: never).
MAX_UNCERTAINTY: float | None = _CONFIG.get("max_uncertainty", 0.02)
#: ``detect_switches`` settings: max_switches, min_segment, penalty, stride, magnitude.
DETECT_SWITCHES: dict = dict(_CONFIG["detect_switches"])
