"""Profile estimation on regions of interest (paper §3.2)."""

from .config import EstimationConfig
from .profile import ProfileEstimate, ProfileEstimator, fit_line, regions

__all__ = ["EstimationConfig", "ProfileEstimate", "ProfileEstimator", "fit_line", "regions"]
