"""The link to the arm will live here: planned swings streamed to the arm's 500 Hz controller.

It will hold a versioned, authenticated wire protocol for trajectory segments, the arm-side
server with its own safety checks and watchdog, its backends (the simulated WAM first), and
the planner-side client.
"""
