"""The meshcat browser view will live here: planned swings and simulated episodes, previewed.

It will build the scene from the URDF (the WAM with its bat, the work plane, the object,
the target), animate a swing, and export static pages. It only reads the typed results of
the planning and simulation layers; nothing in the library imports it.
"""
