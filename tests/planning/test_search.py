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


def test_compiled_boundary_distance_equals_scipys_transform():
    """The compiled distance (boundary cells only) against scipy's exact transform on random
    blobs and wedges with unequal spacings, and the same ranking."""
    from scipy.ndimage import distance_transform_edt, gaussian_filter

    from wambat.planning.choice_numba import boundary_distance

    rng = np.random.default_rng(42)
    for k in range(30):
        shape = tuple(rng.integers(5, 60, 2))
        found = gaussian_filter(rng.random(shape), 2.0) > 0.5 + 0.02 * (k % 5)
        if not found.any():
            continue
        s = rng.uniform(0.01, 1.0, 2)
        ref = distance_transform_edt(np.pad(found, 1), sampling=s)[1:-1, 1:-1]
        assert np.allclose(boundary_distance(found, *s), ref, rtol=1e-14, atol=0)
        phi1, omega2 = np.linspace(0, 1, shape[0]), np.linspace(-3, 3, shape[1])
        assert (choose_innermost(phi1, omega2, found, limit=5)
                == choose_innermost(phi1, omega2, found, limit=5, compiled=False))
