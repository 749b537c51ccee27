"""The meshcat browser view: planned swings and simulated episodes, previewed (issue 15).

- `scene`: the viewer's input, `SwingScene` (the swing on the 2 ms knots, the object's poses,
  the estimated and predicted flights, the target, the contact point and normal).
- `adapters`: a scene from a planner's `Plan`; `planned_scene`: one planning cycle from a
  given object state or on the demo's throw; `episode_scene`: a simulated episode's record
  and series (with or without a strike).
- `session`: show a scene for the commands (serve for a while, write the page, stop).
- `follow_through`: the smooth stop drawn after t*.
- `frames`: Π in the URDF's world and the orthographic camera that faces it.
- `draw`, `view`: the meshcat objects; `SwingView`, the live view with its own server, the
  swing as an animation at 500 frames/s, the static page.

It only reads the typed results of the planning and simulation layers; nothing in the library
imports it. Importing this package does not import meshcat: the submodules `draw` and `view` do.
"""

from wambat.viewer.scene import KNOT, FlightPath, SwingScene, TargetPlacement

__all__ = ["KNOT", "FlightPath", "SwingScene", "TargetPlacement"]
