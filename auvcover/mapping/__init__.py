"""Local probabilistic map (OctoMap) of the sonar returns (paper §3.1)."""

from .config import MappingConfig

__all__ = ["LocalMap", "MappingConfig"]


_LAZY = {"LocalMap": "local_map"}


def __getattr__(name: str):
    # the config module is imported by the mission schema (and so by `plan`); the
    # algorithms pull in trimesh, embree and OctoMap, so they load on first use
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
