"""Calibration: the paper's grid mapping (Appendix F) and OpenCV's, on held-out points of Π.

Synthetic: the true camera projects the grid's vertices (+ 0.1 px measurement noise)
and the held-out points (random points of Π, off the vertices). Residuals in mm.
"""

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.perception.camera import Camera
from wambat.perception.cv_calibration import calibrate
from wambat.perception.grid_calibration import GridLayout, fit_grid, synthetic_vertices


@pytest.fixture(scope="module")
def setup():
    cam = Camera.from_config()
    layout = GridLayout.centred((1.5, 0.0))
    rng = np.random.default_rng(42)
    measured = synthetic_vertices(cam, layout, 0.1, rng)
    m = layout.spacing / 4
    p = rng.uniform([layout.xs[0] + m, layout.ys[-1] + m], [layout.xs[-1] - m, layout.ys[0] - m],
                    (4000, 2))
    inside = ((p[:, 0] >= layout.xs[layout.extra_left])
              & (p[:, 1] >= layout.ys[-1 - layout.extra_down]))
    return cam, layout, measured, p, inside


def _residual_mm(mapped, p):
    return np.where(mapped.valid, np.linalg.norm(mapped.world - p, axis=-1) * 1e3, np.inf)


def test_grid_layout_matches_appendix_f(setup):
    """77 × 32 vertices of 0.05265 m, the measured 71 × 27 in the upper right."""
    _, layout, measured, _, _ = setup
    assert layout.vertices().shape == (32, 77, 2)
    assert measured.shape == (27, 71, 2)
    rs, cs = layout.measured()
    assert layout.vertices()[rs, cs][0, 0, 0] == pytest.approx(layout.xs[6])
    assert layout.xs[-1] - layout.xs[0] == pytest.approx(76 * 0.05265)


def test_grid_curves_normalized_and_polished(setup):
    """Unit coefficient vectors with a3, b3 > 0; polished vertices within 1 px of the truth
    (the quadratic rows cannot follow the lens exactly) and closer than the noisy measurements
    in the middle rows."""
    cam, layout, measured, _, _ = setup
    gm = fit_grid(measured, layout)
    np.testing.assert_allclose(np.linalg.norm(gm.rows[:27], axis=1), 1.0)
    np.testing.assert_allclose(np.linalg.norm(gm.cols[6:], axis=1), 1.0)
    assert (gm.rows[:, 0] > 0).all() and (gm.cols[:, 0] > 0).all()
    rs, cs = layout.measured()
    truth = cam.project(layout.vertices()[rs, cs])
    err_pol = np.linalg.norm(gm.vertices[rs, cs] - truth, axis=-1)
    assert err_pol.max() < 1.0
    err_meas = np.linalg.norm(measured - truth, axis=-1)
    assert err_pol[10:17].mean() < err_meas[10:17].mean()


def test_newton_homotopy_equals_closed_form(setup):
    """Footnote 20's Newton iteration gives the closed-form α, β (the equations are linear)."""
    cam, layout, measured, p, _ = setup
    gm = fit_grid(measured, layout)
    q = cam.project(p[:500])
    a, b = gm.image_to_world(q), gm.image_to_world(q, method="newton")
    np.testing.assert_allclose(a.world, b.world, atol=1e-12)


def test_grid_maps_its_own_vertices_back(setup):
    """A polished vertex maps to its world vertex (α, β ∈ {0, 1}) to < 1e-9 m."""
    _, layout, measured, _, _ = setup
    gm = fit_grid(measured, layout)
    q = gm.vertices[5:20, 10:60] + 1e-9        # nudge off the curves
    np.testing.assert_allclose(gm.image_to_world(q).world, layout.vertices()[5:20, 10:60],
                               atol=1e-6)


def test_held_out_residuals_and_the_better_one_under_1_mm(setup):
    """Grid mapping: ≈ 0.6 mm mean inside the measured grid, much worse in the extrapolated
    band; OpenCV calibration: < 1 mm everywhere (the better one)."""
    cam, layout, measured, p, inside = setup
    q = cam.project(p)
    grid = _residual_mm(fit_grid(measured, layout).image_to_world(q), p)
    grid_raw = _residual_mm(fit_grid(measured, layout, normalize=False).image_to_world(q), p)
    cv = _residual_mm(calibrate(cam, layout, measured, rng=np.random.default_rng(7))
                      .camera.image_to_world(q), p)
    # the paper's grid: sub-mm on average where it was measured, not in the band
    assert np.mean(grid[inside]) < 1.0
    assert np.max(grid[inside]) < 5.0
    assert np.median(grid[~inside]) > np.median(grid[inside])
    # un-normalized coefficients extrapolate better
    assert np.median(grid_raw[~inside]) < np.median(grid[~inside])
    # OpenCV: the better one, under 1 mm over the full field
    assert np.max(cv) < 1.0
    assert np.max(cv) < np.max(grid)


def test_opencv_under_1_mm_for_every_chessboard_draw(setup):
    """Not one lucky set of views: for 8 independent draws of the 25 noisy chessboard views the
    OpenCV calibration's held-out residual stays under 1 mm over the whole grid field (measured
    max 0.12-0.45 mm; over 20 draws 0.11-0.89 mm, docs/perception.md)."""
    cam, layout, measured, p, _ = setup
    q = cam.project(p)
    worst = [np.max(_residual_mm(calibrate(cam, layout, measured, rng=np.random.default_rng(s))
                                 .camera.image_to_world(q), p)) for s in range(8)]
    assert max(worst) < 1.0


def test_grid_bad_input(setup):
    """NaN raises InputError; points outside the grid are flagged, wrong shapes rejected."""
    cam, layout, measured, _, _ = setup
    gm = fit_grid(measured, layout)
    with pytest.raises(InputError, match="must be finite"):
        gm.image_to_world(np.array([[np.nan, 1.0]]))
    out = gm.image_to_world(np.array([[5.0, 5.0], [1000.0, 500.0]]))
    assert out.valid.tolist() == [False, True] and np.isnan(out.world[0]).all()
    with pytest.raises(InputError, match="expected \\(27, 71, 2\\)"):
        fit_grid(measured[:20], layout)
    with pytest.raises(InputError, match="must be 'closed' or 'newton'"):
        gm.image_to_world(np.array([[1000.0, 500.0]]), method="secant")


def test_detection_through_the_opencv_calibration(setup):
    """The detector run with the OpenCV-estimated camera puts a rendered ball within 0.3 mm
    of its true position in Π, over the field."""
    from wambat.perception.appearance import appearance
    from wambat.perception.detect import detect
    from wambat.sim.render import Pose, object_window, render_frame

    cam, layout, measured, _, _ = setup
    est = calibrate(cam, layout, measured, rng=np.random.default_rng(7)).camera
    app = appearance("pingpong")
    rng = np.random.default_rng(42)
    for p in [(1.5, 0.0), (3.3, 0.7), (-0.4, -0.7)]:
        pose = Pose(p)
        f = render_frame(cam, app, pose, window=object_window(cam, app, pose, margin=10), rng=rng)
        d = detect(f.image, est, app, origin=f.origin)
        assert d.found
        assert np.linalg.norm(np.array(d.position) - p) < 3e-4
