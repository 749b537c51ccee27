"""Shared builders for the link tests: swings planned with the quartic from a reference."""

from __future__ import annotations

import numpy as np

from wambat.link.segment import SwingSegment
from wambat.trajectory.base import StartState, Terminal
from wambat.trajectory.quartic.generator import coefficients

KEY = b"test-key-0123456789abcdef"
START = np.array([0.5, 1.2])      # [rad] a pose well inside every range


def swing(reference, t_a: float, target=(0.6, 1.4), speed=(0.8, 2.5), tau: float = 0.3,
          follow: float | None = None) -> SwingSegment:
    """A quartic (59) swing from the reference (angle, velocity, acceleration) at t_a; its
    T_f `follow` [s], by default the duration of the follow-through law's stop."""
    angle, velocity, acceleration = (np.asarray(v, float) for v in reference)
    c = np.stack([coefficients(StartState(angle[j], velocity[j], acceleration[j]),
                               Terminal(target[j], speed[j]), tau) for j in range(2)])
    if follow is None:
        follow = max(max(j.duration for j in SwingSegment(t_a, t_a + tau, 1.0, c).stops()),
                     1e-3)
    return SwingSegment(t_a, t_a + tau, follow, c)
