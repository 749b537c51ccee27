"""The region mode's choice rule: the cell farthest from Ξ's boundary in scaled coordinates."""

from __future__ import annotations

import numpy as np

from wambat.planning.search import choose_innermost


def test_innermost_of_a_rectangle_is_its_centre_whatever_the_axes_units():
    phi1 = np.linspace(-0.2, 0.2, 41)             # rad: a narrow extent
    omega2 = np.linspace(-5.0, 5.0, 41)           # rad/s: a wide one
    found = np.zeros((41, 41), bool)
    found[5:36, 10:31] = True                     # rows 5..35, columns 10..30
    (row, col), *_ = choose_innermost(phi1, omega2, found)
    assert (row, col) == (20, 20)


def test_innermost_avoids_the_narrow_end_of_a_wedge():
    """A wedge narrowing towards large φ1 (as Fig. 11): the choice lies in its wide half."""
    phi1 = np.linspace(0.0, 1.0, 50)
    omega2 = np.linspace(-1.0, 1.0, 50)
    j, k = np.meshgrid(np.arange(50), np.arange(50), indexing="ij")
    found = np.abs(k - 25) <= (50 - j) // 2
    (row, col), *rest = choose_innermost(phi1, omega2, found)
    assert found[row, col] and row < 25 and abs(col - 25) <= 2
    # ranked: every cell once, farthest first
    assert len(rest) + 1 == int(found.sum())
