"""The on-line pipeline: the one step loop above the simulator, the perception stack, the
control and the recording (paper §6.1).

- :mod:`.stack`: :class:`OnlineStack`, what runs on the vehicle (executor, local map,
  profile estimator, safety filter), fed only with navigation estimates, DVL velocities,
  sonar beams, bottom-looking pings and the prior;
- :mod:`.evidence`: the obstacle points the safety filter keeps the hull clear of;
- :mod:`.loop`: :func:`run`, the step loop written as the paper's stages, with the
  simulator feeding the stack;
- :mod:`.replay`: a log's recorded inputs fed back through a fresh stack.
"""

from .loop import StepLoop, run
from .result import MissionResult, Progress
from .stack import OnlineStack

__all__ = ["run", "MissionResult", "Progress", "OnlineStack", "StepLoop"]
