"""cvasoccer: vision-based state space construction for robot learning.

A reference implementation of Uchibe, Asada and Hosoda (ICCV 1998): canonical variate analysis with
AIC order selection, a soccer world seen through software cameras, and Sarsa(λ) or Q-learning on the
estimated states.

>>> import cvasoccer
>>> isinstance(cvasoccer.__version__, str)
True
"""

from __future__ import annotations

import importlib.util

from cvasoccer._cvasoccer import __version__
from cvasoccer.errors import (
    ConfigError,
    CvaSoccerError,
    FileError,
    InternalError,
    InvalidInputError,
    NonFiniteError,
    NumericalError,
    ShapeError,
    TooFewSamplesError,
    WorkerError,
)
from cvasoccer.identification import Estimator, Model, identify
from cvasoccer.world import (
    ACTIONS,
    FEATURE_NAMES,
    Snapshot,
    Soccer,
    SoccerBatch,
    World,
    WorldBatch,
    default_config,
    default_task_config,
)

# The Gymnasium environments register themselves when gymnasium is installed (the `envs` extra).
if importlib.util.find_spec("gymnasium") is not None:
    import cvasoccer.envs  # noqa: F401

__all__ = [
    "__version__",
    "ACTIONS",
    "FEATURE_NAMES",
    "ConfigError",
    "CvaSoccerError",
    "Estimator",
    "FileError",
    "InternalError",
    "InvalidInputError",
    "Model",
    "NonFiniteError",
    "NumericalError",
    "ShapeError",
    "Snapshot",
    "TooFewSamplesError",
    "WorkerError",
    "Soccer",
    "SoccerBatch",
    "default_config",
    "default_task_config",
    "identify",
]
