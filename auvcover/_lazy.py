"""Deferred imports of heavy optional-path modules.

``import trimesh`` costs ~0.75 s here; planning a grid never needs it, so the modules that
use trimesh only for meshes import this proxy instead and pay the cost on first use.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

__all__ = ["LazyModule", "trimesh"]


class LazyModule:
    """A stand-in for a module, imported on first attribute access."""

    def __init__(self, name: str) -> None:
        self._name = name
        self._module: ModuleType | None = None

    def __getattr__(self, attr: str) -> Any:
        if self._module is None:
            self._module = importlib.import_module(self._name)
        return getattr(self._module, attr)


trimesh = LazyModule("trimesh")
