"""The simulated executor: a pymunk brush with the offset effect, uneven paper, an angled camera.

``SimExecutor(SimConfig())`` implements :class:`robodraw_env.executor.Executor`; see
``configs/sim.yaml`` for the physical parameters.
"""

from robodraw_env.sim.config import (
    BrushConfig,
    CameraConfig,
    PaperConfig,
    RandomizeConfig,
    SimConfig,
    load_sim_config,
    training_config,
)
from robodraw_env.sim.sim_executor import SimExecutor

__all__ = ["BrushConfig", "CameraConfig", "PaperConfig", "RandomizeConfig", "SimConfig",
           "SimExecutor", "load_sim_config", "training_config"]
