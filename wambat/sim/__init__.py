"""The simulated world beside the pipeline: synthetic frames and flights, and the demo.

- `render`: ray-cast camera frames of the three objects (motion blur, sensor noise);
- `synthetic`: flights integrated with the full model (35) and their noisy measurements;
- `demo`: the demonstration behind `make demo`.

The closed-loop simulator and its campaigns (true flight, camera in the loop, the arm's
dynamics, contact) come here. The library never imports this package.
"""
