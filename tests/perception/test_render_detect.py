"""Rendered frames → detection: sub-pixel centroids, orientation from the markers, tracking.

Frames are rendered in small windows around the object (full frames only for the
tracker). Truth is the projection of the object's true centre (mid-exposure) and θ_o.
Motion: 6 m/s with a 1 ms exposure (3 px of blur at the centre), spinning at 15 rad/s.
"""

import math

import numpy as np
import pytest

from wambat.perception.appearance import appearance
from wambat.perception.detect import ball_silhouette_offset, detect
from wambat.perception.tracker import TrackMode, TrackState, track
from wambat.sim.render import Pose, object_window, render_frame

POSITIONS = [(1.5, 0.0), (3.3, 0.7), (-0.4, -0.7), (0.4, 0.5)]  # centre, corners of the field



def _detect(cam, app, pose, rng, exposure=0.0, **kw):
    frame = render_frame(cam, app, pose, window=object_window(cam, app, pose, exposure, margin=10),
                         exposure=exposure, rng=rng, **kw)
    return detect(frame.image, cam, app, origin=frame.origin)


def _angle_error(a, b):
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def test_ball_at_rest_below_0_3_px(cam):
    """Static ping pong ball over the field: centre error < 0.3 px (measured ≈ 0.02 px)."""
    rng = np.random.default_rng(42)
    app = appearance("pingpong")
    errs = []
    for pos in POSITIONS:
        for _ in range(3):
            p = np.array(pos) + rng.uniform(-0.01, 0.01, 2)
            d = _detect(cam, app, Pose(tuple(p)), rng)
            assert d.found, d.reason
            errs.append(np.linalg.norm(np.array(d.center) - cam.project(p)))
    assert max(errs) < 0.3
    assert max(errs) < 0.05  # what it actually reaches


def test_ball_in_motion_below_1_px(cam):
    """6 m/s, 1 ms exposure: the blurred centroid is the mid-exposure centre to < 1 px
    (measured < 0.02 px; 8 m/s with 5 ms of blur over the whole image: 0.084 px max)."""
    rng = np.random.default_rng(42)
    app = appearance("pingpong")
    errs = []
    for pos in POSITIONS:
        heading = rng.uniform(0, 2 * math.pi)
        vel = 6.0 * np.array([math.cos(heading), math.sin(heading)])
        d = _detect(cam, app, Pose(pos, velocity=tuple(vel)), rng, exposure=1e-3)
        assert d.found, d.reason
        errs.append(np.linalg.norm(np.array(d.center) - cam.project(np.array(pos))))
    assert max(errs) < 1.0
    assert max(errs) < 0.05  # what it actually reaches


def test_ball_silhouette_offset_matches_dense_rendering(cam):
    """The predicted silhouette-centroid offset equals a noise-free 8×8-supersampled render's."""
    rng = np.random.default_rng(42)
    app = appearance("pingpong")
    p = np.array([3.3, 0.7])
    pose = Pose(tuple(p))
    frame = render_frame(cam, app, pose, window=object_window(cam, app, pose, margin=6),
                         noise_sigma=0.0, supersample=8, rng=rng)
    img = frame.image.max(axis=2).astype(float) - 38.0           # backdrop V = max(BGR)
    img = np.clip(img / (235.0 - 38.0), 0, 1)
    img[img < 0.01] = 0.0
    v, u = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    centroid = np.array([(img * u).sum(), (img * v).sum()]) / img.sum() + frame.origin
    measured = centroid - cam.project(p)
    predicted = ball_silhouette_offset(cam, app.ball_radius, p)
    assert np.linalg.norm(measured - predicted) < 0.01


@pytest.mark.parametrize(("name", "supersample"), [("dumbbell", 3), ("square", 4)])
def test_orientation_below_2_degrees(cam, name, supersample):
    """Angle sweep at the centre and three corners of the field, every other pose moving at
    8 m/s in a random direction (1 ms exposure, 4 px of blur, 15 rad/s): error < 2°
    (measured ≤ 0.2° dumbbell, ≤ 0.9° square), centre < 0.3 px."""
    rng = np.random.default_rng(42)
    app = appearance(name)
    worst, worst_px = 0.0, 0.0
    for k, pos in enumerate([(1.5, 0.0), (3.3, 0.7), (-0.4, -0.7), (3.3, -0.7)]):
        for j, ang in enumerate(np.linspace(-math.pi, math.pi, 6, endpoint=False) + 0.3 * k):
            moving = j % 2 == 1
            head = rng.uniform(0, 2 * math.pi)
            vel = 8.0 * np.array([math.cos(head), math.sin(head)]) if moving else (0.0, 0.0)
            pose = Pose(pos, ang, velocity=tuple(vel), angular_velocity=15.0 if moving else 0.0)
            d = _detect(cam, app, pose, rng, exposure=1e-3 if moving else 0.0,
                        supersample=supersample)
            assert d.found, d.reason
            worst = max(worst, _angle_error(d.angle, ang))
            err_px = np.linalg.norm(np.array(d.center) - cam.project(np.array(pos)))
            worst_px = max(worst_px, err_px)
    assert math.degrees(worst) < 2.0
    assert worst_px < 0.3


def test_square_centre_unbiased_where_cork_and_tape_mix(cam):
    """Regression: V = max(B, G, R) of a pixel that mixes cork and tape is below both
    (max of a mean < mean of maxes), which made the square's silhouette coverage dip along
    the tapes' edges and biased its centre by ≈ 0.06 px; the unmixed coverage (1 − backdrop
    fraction) leaves < 0.01 px on a noise-free frame on the optical axis."""
    app = appearance("square")
    for ang in (0.5, 2.0):
        d = _detect(cam, app, Pose((1.5, 0.0), ang), np.random.default_rng(42), noise_sigma=0.0)
        assert np.linalg.norm(np.array(d.center) - cam.project(np.array([1.5, 0.0]))) < 0.01


def test_square_angle_insensitive_to_motion_blur(cam):
    """Regression: blur adds L²/12 along the motion to the tapes' covariance, which turns the
    T's major axis by L²/12 · sin 2φ / (2 Δλ). With the earlier T (principal variances only
    1.44× apart) 8 mm of blur turned it by up to 2.2° (1.9° at 30° to the stem); the current
    T (5.3×) by ≤ 0.55°, 0.48° here (noise-free, 8 m/s for 1 ms, motion at 30° and 60° to
    the stem, on the optical axis)."""
    app = appearance("square")
    for ang, heading in ((0.3, 0.3 + math.pi / 6), (1.2, 1.2 - math.pi / 3)):
        vel = (8.0 * math.cos(heading), 8.0 * math.sin(heading))
        d = _detect(cam, app, Pose((1.5, 0.0), ang, velocity=vel), np.random.default_rng(42),
                    exposure=1e-3, noise_sigma=0.0)
        assert math.degrees(_angle_error(d.angle, ang)) < 0.7


def test_full_frame_search_keeps_the_square_whole(cam):
    """Regression: the decimated full-frame search thresholded the red channel, on which the
    square's blue tapes are dark, so the T could cut the square's coarse silhouette and the
    window around the largest piece was too small ("touches the window border"); max(B, R)
    is high on every object's every part. Noise-free square on the optical axis, 8 angles."""
    app = appearance("square")
    for ang in np.linspace(0.0, math.pi, 8, endpoint=False):
        d = _detect(cam, app, Pose((1.5, 0.0), ang), np.random.default_rng(42), noise_sigma=0.0)
        assert d.found, (ang, d.reason)


def test_no_object_is_a_result_not_an_exception(cam):
    """Empty frames, wrong images and objects cut by the window edge give found=False + reason."""
    rng = np.random.default_rng(42)
    app = appearance("pingpong")
    empty = render_frame(cam, app, Pose((50.0, 50.0)), window=(0, 0, 200, 100), rng=rng)
    d = detect(empty.image, cam, app)
    assert not d.found and d.reason.startswith("no object")
    assert math.isnan(d.center[0])
    bad = detect(np.zeros((10, 10), np.float32), cam, app)
    assert not bad.found and "BGR uint8" in bad.reason
    p = np.array([1.5, 0.0])
    frame = render_frame(cam, app, Pose(tuple(p)), window=(900, 450, 250, 200), rng=rng)
    uv = cam.project(p)
    cut = detect(frame.image, cam, app, window=(int(uv[0]) - 2, 450, 40, 200), origin=frame.origin)
    assert not cut.found and cut.reason == "object touches the window border"
    p_edge = cam.image_to_world(np.array([3.0, 500.0])).world          # half out of the image
    edge = render_frame(cam, app, Pose(tuple(p_edge)), window=(0, 400, 200, 200), rng=rng)
    off = detect(edge.image, cam, app, origin=edge.origin)
    assert not off.found and off.reason == "object touches the image border"


def test_tracking_window_then_loss_then_full_frame_recovery(cam):
    """Frames: 1 full search; 2 in the window; 3 empty (a miss); 4 far off, found by full search."""
    rng = np.random.default_rng(42)
    app = appearance("pingpong")
    def frame(p):
        return render_frame(cam, app, Pose(p), rng=rng).image
    state = TrackState()
    s1 = track(frame((2.0, 0.2)), state, cam, app)
    assert s1.detection.found and s1.mode == TrackMode.FULL
    s2 = track(frame((1.97, 0.2)), s1.state, cam, app)
    nan_guess = track(frame((1.97, 0.2)), s1.state, cam, app, predicted_px=(np.nan, np.nan))
    assert nan_guess.detection.found and nan_guess.mode == TrackMode.FULL   # NaN: no window
    assert s2.detection.found and s2.mode == TrackMode.WINDOW
    assert s2.window[2] < 70
    s3 = track(frame((50.0, 0.0)), s2.state, cam, app)
    assert not s3.detection.found and s3.state.misses == 1
    p4 = np.array([0.5, -0.4])
    img4 = frame(tuple(p4))
    told = track(img4, s3.state, cam, app, predicted_px=tuple(cam.project(p4) + 5.0))
    assert told.detection.found and told.mode == TrackMode.WINDOW        # the estimator's guess
    s4 = track(img4, s3.state, cam, app)
    assert s4.detection.found and s4.mode == TrackMode.FULL and s4.state.misses == 0
    assert np.linalg.norm(np.array(s4.detection.center) - cam.project(p4)) < 0.3


def test_plane_moments_match_exact_mapping_of_dense_points(cam):
    """plane_centroid / plane_covariance (moments carried by J, H, ∇a) equal the moments of
    densely sampled image points each mapped exactly to Π, weighted by the area element."""
    from wambat.perception.detect import plane_centroid, plane_covariance

    rng = np.random.default_rng(42)
    # a "T" in Π near a corner of the field, sampled uniformly in the world, then imaged
    body = np.concatenate([rng.uniform([0.014, -0.028], [0.026, 0.028], (30000, 2)),
                           rng.uniform([-0.026, -0.006], [0.014, 0.006], (21000, 2))])
    c, s = math.cos(0.8), math.sin(0.8)
    world = body @ np.array([[c, s], [-s, c]]) + [-0.3, -0.7]
    uv = cam.project(world)
    # image moments of the same shape need image-uniform weights: 1 / area element
    J = cam.jacobian_to_world(uv)
    w = 1.0 / np.abs(np.linalg.det(J))
    mu = w @ uv / w.sum()
    d = uv - mu
    cov = (d * w[:, None]).T @ d / w.sum()
    m3 = np.einsum("n,ni,nj,nk->ijk", w, d, d, d) / w.sum()
    true_mean = world.mean(axis=0)
    true_cov = np.cov((world - true_mean).T, bias=True)
    err = np.linalg.norm(plane_centroid(cam, mu, cov) - true_mean)                 # [m]
    assert err < 3e-5
    assert np.linalg.norm(cam.image_to_world(mu).world - true_mean) > 5 * err       # uncorrected
    C = plane_covariance(cam, mu, cov, m3)
    np.testing.assert_allclose(C, true_cov, rtol=0, atol=3e-7)
    axis = lambda M: math.atan2(np.linalg.eigh(M)[1][1, 1], np.linalg.eigh(M)[1][0, 1])  # noqa: E731
    assert math.degrees(abs(axis(C) - axis(true_cov))) < 0.1
