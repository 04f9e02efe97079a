"""Profile estimation on regions of interest (paper §3.2)."""

from .config import EstimationConfig

__all__ = ["EstimationConfig", "ProfileEstimate", "ProfileEstimator", "fit_line", "regions"]


_LAZY = {
    "ProfileEstimate": "profile",
    "ProfileEstimator": "profile",
    "fit_line": "profile",
    "regions": "profile",
}


def __getattr__(name: str):
    # the config module is imported by the mission schema (and so by `plan`); the
    # algorithms pull in trimesh, embree and OctoMap, so they load on first use
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
