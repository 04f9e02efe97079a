"""Local probabilistic map (OctoMap) of the sonar returns (paper §3.1)."""

from .config import MappingConfig
from .local_map import LocalMap

__all__ = ["LocalMap", "MappingConfig"]
