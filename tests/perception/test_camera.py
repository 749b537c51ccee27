"""Camera model: OpenCV's pinhole + distortion at the paper's camera; image ↔ Π round trips."""

import cv2
import numpy as np
import pytest

from wambat.errors import InputError


def test_design_values_match_the_paper_camera(cam):
    """f = 6 mm / 5.5 µm = 1090.9 px; 2.2 m away the centre pixel covers ≈ 2.0 mm of Π."""
    assert cam.K[0, 0] == pytest.approx(6e-3 / 5.5e-6)
    assert (cam.width, cam.height) == (2048, 1088)
    assert cam.metres_per_pixel() == pytest.approx(2.2 * 5.5e-6 / 6e-3, rel=1e-6)
    np.testing.assert_allclose(cam.origin, [1.5, 0.0, 2.2], atol=1e-12)
    # the optical axis meets Π at `center`, imaged at the principal point
    np.testing.assert_allclose(cam.project(np.array([1.5, 0.0])), [1023.5, 543.5], atol=1e-9)


def test_field_of_view_exceeds_four_metres(cam):
    """The strong barrel distortion widens the field: the image's mid-row spans > 4 m of Π."""
    edges = cam.image_to_world(np.array([[-0.5, 543.5], [2047.5, 543.5]])).world
    assert edges[1, 0] - edges[0, 0] > 4.0


def test_projection_matches_an_independent_distortion_formula(cam):
    """cv2.projectPoints agrees with the radial-tangential formula written out here."""
    rng = np.random.default_rng(42)
    p = rng.uniform([-0.5, -0.8], [3.5, 0.8], (200, 2))
    x, y = (p[:, 0] - 1.5) / 2.2, -(p[:, 1] - 0.0) / 2.2            # camera y points down
    k1, k2, p1, p2, k3 = cam.dist
    r2 = x * x + y * y
    rad = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    f = cam.K[0, 0]
    np.testing.assert_allclose(cam.project(p), np.stack([f * xd + 1023.5, f * yd + 543.5], -1),
                               atol=1e-9)


def test_image_world_round_trip_over_the_whole_image(cam):
    """image → Π → image returns the pixel to < 1e-5 px everywhere, batched over any shape."""
    rng = np.random.default_rng(42)
    q = rng.uniform([0, 0], [2047, 1087], (50, 40, 2))
    back = cam.project(cam.image_to_world(q).world)
    assert back.shape == q.shape
    assert np.max(np.abs(back - q)) < 1e-5


def test_world_image_round_trip_on_the_grid(cam):
    """Π → image → Π to < 1 µm over the 4 m × 1.6 m field."""
    X, Y = np.meshgrid(np.linspace(-0.5, 3.5, 41), np.linspace(-0.8, 0.8, 17))
    p = np.stack([X, Y], -1)
    res = cam.image_to_world(cam.project(p))
    assert res.valid.all()
    assert np.max(np.abs(res.world - p)) < 1e-6


def test_plane_above_pi(cam):
    """Mapping to the plane z = h: the point projected from height h comes back."""
    p3 = np.array([[3.0, 0.5, 0.009], [0.0, -0.6, 0.009]])
    res = cam.image_to_world(cam.project(p3), z=0.009)
    np.testing.assert_allclose(res.world, p3[:, :2], atol=1e-9)


def test_tight_undistort_criteria_beat_opencv_default(cam):
    """Default undistortPoints leaves > 1e-3 px at the corners; ours < 1e-5 px."""
    corner = np.array([[[5.0, 5.0]]])
    loose = cv2.undistortPoints(corner, cam.K, cam.dist)
    P = np.concatenate([loose.reshape(1, 2), [[1.0]]], axis=1)
    back, _ = cv2.projectPoints(P, np.zeros(3), np.zeros(3), cam.K, cam.dist)
    assert np.abs(back.reshape(2) - corner.reshape(2)).max() > 1e-3
    tight = cam.project(cam.image_to_world(corner.reshape(1, 2)).world)
    assert np.abs(tight - corner.reshape(1, 2)).max() < 1e-5


def test_bad_input(cam):
    """NaN raises InputError naming the argument; points outside the image are flagged."""
    with pytest.raises(InputError, match="pixels .* must be finite"):
        cam.image_to_world(np.array([[np.nan, 3.0]]))
    with pytest.raises(InputError, match="points .* must be finite"):
        cam.project(np.array([[np.inf, 0.0]]))
    with pytest.raises(InputError, match="expected trailing shape"):
        cam.image_to_world(np.zeros((3, 3)))
    with pytest.raises(InputError, match="expected trailing 2 or 3"):
        cam.project(np.zeros((3, 4)))
    res = cam.image_to_world(np.array([[100.0, 100.0], [-50.0, 10.0], [10.0, 2000.0]]))
    assert res.valid.tolist() == [True, False, False]
    assert np.isnan(res.world[1:]).all()
