"""PredictedState: where the object will be, from an estimate, and whether it reaches the target.

- `predictors`: the registry `PREDICTORS` ("closed_form", "rk4", "gravity") with one interface
  over the flight models of `wambat.model.flight`;
- `crossing`: the task test of Section 6 step 2(b)ii (`task_test`);
- `fitting`: the drag and Magnus coefficients e_d, e_m from measured flights (Appendix G);
- `flight_data`: the measured ping-pong flights, read and projected onto their planes;
- `real_flights`: the flight model and the predictors checked on those flights.
"""

from wambat.prediction.crossing import (
    Crossing,
    task_test,
)
from wambat.prediction.predictors import (
    PREDICTORS,
    FlightPredictor,
    get_predictor,
)

__all__ = [
    "Crossing",
    "PREDICTORS",
    "FlightPredictor",
    "get_predictor",
    "task_test",
]
