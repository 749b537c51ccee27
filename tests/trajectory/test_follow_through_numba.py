"""The compiled stop pieces (`wambat.trajectory.follow_through_numba`) equal the Python law's
`stop_pieces` bit for bit: thousands of random batting states, the edge cases of the law's
tests (beyond Ψ, braking beyond Ψ, velocity crossing zero, rest, one joint at rest), and
states whose figures overflow."""

from __future__ import annotations

import numpy as np
import pytest

from wambat.config import JointLimits
from wambat.trajectory.follow_through import magnitudes, stop_pieces
from wambat.trajectory.follow_through_numba import (
    MAX_BREAKS,
    MAX_PIECES,
    stop_pieces_arrays,
    stop_pieces_into,
)

J1 = JointLimits((-0.35, 3.57), (-1.6, 1.6), (-8.0, 8.0), (-100.0, 100.0), (-84.0, 84.0))
J2 = JointLimits((-0.9, 2.9077), (-5.0, 5.0), (-60.0, 60.0), (-800.0, 800.0), (-27.0, 27.0))
MAGNITUDES = np.array([magnitudes(J1), magnitudes(J2)])


def _same(state) -> tuple[int, int]:
    """Assert the compiled pieces of one state (θ, ω, α each (2,)) are the Python law's, bit
    for bit (NaN where it has NaN); returns (pieces, breaks) for the callers' coverage."""
    angle, velocity, acceleration = (np.asarray(x, dtype=float) for x in state)
    want_breaks, want = stop_pieces(angle.tolist(), velocity.tolist(), acceleration.tolist(),
                                    (J1, J2))
    breaks, coefficients = stop_pieces_arrays(angle, velocity, acceleration, MAGNITUDES)
    want_c = np.array(want, dtype=float).reshape(-1, 2, 5)
    assert breaks.tolist() == want_breaks or np.array_equal(
        breaks, np.array(want_breaks), equal_nan=True), (state, breaks, want_breaks)
    assert coefficients.shape == want_c.shape, (state, coefficients.shape, want_c.shape)
    assert np.array_equal(coefficients.view(np.int64), want_c.view(np.int64)) or \
        np.array_equal(coefficients, want_c, equal_nan=True), state
    return len(coefficients), len(breaks)


def test_random_batting_states_give_the_python_pieces_bit_for_bit():
    rng = np.random.default_rng(70)
    counts = set()
    for fraction in (0.5, 0.999, 1.3):               # inside Ψ, at it, beyond it
        for _ in range(2000):
            angle = rng.uniform([-0.35, -0.9], [3.57, 2.9077])
            velocity = rng.uniform(-1.0, 1.0, 2) * [1.6, 5.0] * fraction
            acceleration = rng.uniform(-1.0, 1.0, 2) * [8.0, 60.0] * fraction
            counts.add(_same((angle, velocity, acceleration))[0])
    assert counts >= {4, 5, 6}, counts          # some phase ends shared, some not


@pytest.mark.parametrize("v, a", [(1.0, -75.0), (-1.0, 75.0), (4.0, -70.0),   # beyond −Ψ
                                  (-0.5, 55.0), (-3.42, -51.0), (-3.0, -51.0),
                                  (0.0, 61.0), (4.0, 0.0), (0.0, 0.0), (-0.0, -0.0),
                                  (1e-300, 0.0), (0.0, 1e-300), (5.0, 60.0), (-5.0, -60.0)])
def test_the_law_tests_edge_states_give_the_python_pieces(v, a):
    for other in ((0.0, 0.0), (1.2, 5.0), (-1.6, 8.0), (v / 3.0, a / 7.0)):
        _same(([1.0, 1.0], [other[0], v], [other[1], a]))
        _same(([1.0, 1.0], [v / 3.0, other[0] * 3.0], [a / 7.0, other[1] * 7.0]))


def test_rest_gives_no_piece_and_overflow_gives_the_python_answer():
    assert _same(([1.0, 2.0], [0.0, 0.0], [0.0, 0.0])) == (0, 1)
    for big in (1e154, 1e200, 1e308, -1e308, np.inf, -np.inf, np.nan):
        for state in (([1.0, 2.0], [big, 1.0], [0.0, 3.0]), ([1.0, 2.0], [1.0, 0.5], [big, 3.0]),
                      ([big, 2.0], [1.0, 0.5], [2.0, 3.0]), ([1.0, 2.0], [big, -big], [big, big])):
            _same(state)


def test_buffers_are_filled_in_place_within_their_sizes():
    breaks, coefficients = np.full(MAX_BREAKS, -7.0), np.full((MAX_PIECES, 2, 5), -7.0)
    n = stop_pieces_into(np.array([1.0, 2.0]), np.array([1.2, -3.0]), np.array([5.0, 40.0]),
                         MAGNITUDES, breaks, coefficients)
    want_breaks, want = stop_pieces([1.0, 2.0], [1.2, -3.0], [5.0, 40.0], (J1, J2))
    assert n == len(want) and breaks[:n + 1].tolist() == want_breaks
    assert np.array_equal(coefficients[:n], np.array(want).reshape(-1, 2, 5))
    assert np.all(coefficients[n:] == -7.0)              # nothing written past the pieces
