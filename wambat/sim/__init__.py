"""The simulated world beside the pipeline: synthetic frames and flights, and the demo.

- `render`: ray-cast camera frames of the three objects (motion blur, sensor noise);
- `synthetic`: flights integrated with the full model (35) and their noisy measurements;
- `demo`: the demonstration behind `make demo`.

The closed-loop simulator of issue 14 (docs/simulator.md):

- `throws`, `flight`: Section 8's throws and their true rigid-body flight (35), decaying spin;
- `noise`: the default noise model, every source switchable (`NAME=FACTOR`);
- `arm`: `SimulatedArm`, the true arm's dynamics and its 500 Hz tracking;
- `shapes`, `contact`: true shapes, continuous contact, the arm-inclusive Stronge strike;
- `camera`: the camera in the loop (measurement or rendered mode, latency, jitter);
- `targets`: board, pins, net, rings; `episode`: the record of one throw;
- `closed_loop`: one throw through estimator, planner, arm and contact; `campaign`: many.

The library never imports this package.
"""
