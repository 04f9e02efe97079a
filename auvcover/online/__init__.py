"""The on-line pipeline: the one step loop above the simulator, the perception stack, the
control and the recording (paper §6.1).

- :mod:`.stack`: :class:`OnlineStack`, what runs on the vehicle (executor, local map,
  profile estimator), fed only with navigation estimates and sonar beams;
- :mod:`.loop`: :func:`run`, the step loop written as the paper's stages, with the
  simulator feeding the stack;
- :mod:`.backoff`: the legacy true-clearance back-off (the safety-filter stage until the
  sensor-based filter of issue 13 replaces it).
"""

from .loop import StepLoop, run
from .result import MissionResult, Progress
from .stack import OnlineStack

__all__ = ["run", "MissionResult", "Progress", "OnlineStack", "StepLoop"]
