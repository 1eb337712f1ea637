"""The spellings each string setting accepts, declared once for the package and its stubs.

The Rust side accepts the same snake_case names (and its own serialised spellings); a test
checks each alias against the variants the native configuration parser lists.
"""

from __future__ import annotations

from typing import Literal

#: The two tasks.
Task = Literal["shoot", "pass"]
#: What a learner learns on (``"truth"``: the world's true state, a reference no robot has).
State = Literal["current", "current_full", "memory", "window", "cva", "truth"]
#: How a ``"truth"`` learner sees an object's true block.
TruthViewKind = Literal["always", "in_view", "held"]
#: Which camera frames a CVA estimator measures (``"decisions"``: only those the learner decides at).
EstimatorFrames = Literal["every", "decisions"]
#: The paper's tables and figures, and the task diagnostic.
Table = Literal["table1", "table2", "table3", "fig5", "fig6", "diagnostic"]
#: The observed objects.
Object = Literal["ball", "goal", "robot"]
#: Order-selection criteria.
Criterion = Literal["aic", "aicc", "bic", "hq"]
#: How the criterion counts parameters.
ParamCount = Literal["larimore", "full"]
#: How the lag is chosen.
LagRule = Literal["common_sample", "paper", "parsimonious"]
#: The CCA variant.
Method = Literal["future_inputs_removed", "paper_literal"]
#: How the past of the refitted model is chosen (an integer fixes it).
Past = Literal["arx", "search"]
#: How the order of the refitted model is chosen.
OrderRule = Literal["innovation", "simulation", "search"]
#: The state estimator.
EstimatorKind = Literal["kalman", "window"]
#: How the Kalman gain is estimated.
Gain = Literal["regression", "riccati"]
#: What a NaN row does.
Missing = Literal["error", "split"]
#: Which channels are centred.
Centre = Literal["auto", "always", "never"]
#: The initial-state form.
X0Form = Literal["predictor", "simulation"]
#: The vector environment's autoreset modes.
Autoreset = Literal["next_step", "same_step", "disabled"]
#: What an environment observes.
ObservationMode = Literal["features", "image", "state"]
