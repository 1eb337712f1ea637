"""cvasoccer: vision-based state space construction for robot learning.

A reference implementation of Uchibe, Asada and Hosoda (ICCV 1998): canonical variate analysis with
AIC order selection, a soccer world seen through software cameras, and Q-learning on the estimated
states.

>>> import cvasoccer
>>> isinstance(cvasoccer.__version__, str)
True
"""

from __future__ import annotations

from cvasoccer._cvasoccer import __version__
from cvasoccer.errors import (
    ConfigError,
    CvaSoccerError,
    InternalError,
    InvalidInputError,
    NonFiniteError,
    NumericalError,
    ShapeError,
    TooFewSamplesError,
)

__all__ = [
    "__version__",
    "ConfigError",
    "CvaSoccerError",
    "InternalError",
    "InvalidInputError",
    "NonFiniteError",
    "NumericalError",
    "ShapeError",
    "TooFewSamplesError",
]
