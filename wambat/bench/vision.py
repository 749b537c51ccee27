"""Per-frame cost of perception, and the calibrations' held-out residuals.

Measured on rendered frames of the design camera (config/camera.toml), each object at
(3.0, 0.5) m in Π (off-axis, where the distortion is strong):
- detection on the full 2048 × 1088 frame (decimated search + measurement) and in the
  tracking window the tracker would use (`tracker.tracking_window`, default margin);
- image → Π mapping per point (one point per call) and batched, for the camera model
  (the true camera), the OpenCV calibration and the grid mapping of Appendix F;
- the estimation path's per-frame cost from `wambat.bench._estimation.measure()`
  (left out, with a note, if that module is missing), and the sum tracking-window
  detection + estimation per frame against the 1 ms target;
- held-out residuals [mm] of both calibrations on random points of Π, inside the measured
  grid and in the extrapolated band; and of the grid mapping for weaker lenses (the
  config's distortion coefficients scaled by 0.5 and 0.25);
- detection accuracy on rendered frames (random poses, at rest and in motion).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import time
from collections.abc import Callable

import numpy as np

from wambat.bench import timeit_per_call
from wambat.config import load_camera
from wambat.output import Progress
from wambat.perception.appearance import appearance
from wambat.perception.camera import Camera
from wambat.perception.cv_calibration import calibrate
from wambat.perception.detect import detect
from wambat.perception.grid_calibration import GridLayout, fit_grid, synthetic_vertices
from wambat.perception.tracker import tracking_window
from wambat.sim.render import Pose, object_window, render_frame

NAME = "vision"
HELP = "detection (full frame, tracking window), image→Π mapping, calibration residuals"

TARGET_PER_FRAME_S = 1e-3     # tracking-window detection + estimation (issue 5)
BENCH_POSITION = (3.0, 0.5)   # [m] in Π, towards a corner of the field
OBJECTS = ("pingpong", "dumbbell", "square")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--min-time", type=float, default=0.3, help="seconds per timing")
    parser.add_argument("--batch", type=int, default=10_000, help="points per batched mapping call")
    parser.add_argument("--held-out", type=int, default=20_000,
                        help="held-out points for residuals")
    parser.add_argument("--accuracy-poses", type=int, default=8,
                        help="random poses per object and condition in the accuracy sweep"
                             " (0: skip)")
    parser.add_argument("--no-estimation", action="store_true",
                        help="skip the estimation timing (wambat.bench._estimation)")


def _t(fn, min_time: float) -> dict:
    r = timeit_per_call(fn, min_time=min_time)
    return {"best_ms": r["best_s"] * 1e3, "median_ms": r["median_s"] * 1e3}


def _cpu_ms(fn, calls: int = 100, repeat: int = 5) -> float:
    """Best CPU time per call [ms] (time.process_time: robust to other processes' load)."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        for _ in range(calls):
            fn()
        best = min(best, (time.process_time() - t0) / calls)
    return best * 1e3


def _residuals(mapped, p: np.ndarray, inside: np.ndarray) -> dict:
    err = np.linalg.norm(mapped.world - p, axis=-1) * 1e3
    out = {}
    for name, sel in (("measured_grid", inside), ("extrapolated_band", ~inside),
                      ("full_field", np.ones_like(inside))):
        ok = sel & mapped.valid
        out[name] = {"mean_mm": float(np.mean(err[ok])), "max_mm": float(np.max(err[ok])),
                     "points": int(sel.sum()), "not_mapped": int((sel & ~mapped.valid).sum())}
    return out


def accuracy(cam: Camera, n_poses: int, rng: np.random.Generator) -> dict:
    """Detection error on rendered frames: random poses over the field, at rest and in motion.

    Motion: 6 m/s in a random direction, 1 ms exposure, 15 rad/s spin. Errors: |center −
    image of the true centre| [px], |θ detected − θ true| [deg].
    """
    out = {}
    for name in OBJECTS:
        app = appearance(name)
        for cond, speed, exposure, spin in (("rest", 0.0, 0.0, 0.0), ("motion", 6.0, 1e-3, 15.0)):
            px, deg, missed = [], [], 0
            for _ in range(n_poses):
                p = rng.uniform([-0.4, -0.7], [3.4, 0.7])
                head = rng.uniform(0, 2 * np.pi)
                pose = Pose(tuple(p), float(rng.uniform(-np.pi, np.pi)),
                            (speed * np.cos(head), speed * np.sin(head)), spin)
                f = render_frame(cam, app, pose, window=object_window(cam, app, pose, exposure, 10),
                                 exposure=exposure, rng=rng)
                d = detect(f.image, cam, app, origin=f.origin)
                if not d.found:
                    missed += 1
                    continue
                px.append(float(np.linalg.norm(np.array(d.center) - cam.project(p))))
                if app.shape != "ball":
                    wrapped = (d.angle - pose.angle + np.pi) % (2 * np.pi) - np.pi
                    deg.append(float(np.degrees(abs(wrapped))))
            entry = {"poses": n_poses, "missed": missed,
                     "center_px": {"mean": float(np.mean(px)), "max": float(np.max(px))}}
            if deg:
                entry["angle_deg"] = {"mean": float(np.mean(deg)), "max": float(np.max(deg))}
            out[f"{name}_{cond}"] = entry
    out["setup"] = {"motion": "6 m/s, 1 ms exposure, 15 rad/s", "noise_sigma_dn": 2.0,
                    "field_m": [[-0.4, 3.4], [-0.7, 0.7]]}
    return out


def grid_vs_lens_strength(cfg, scales=(1.0, 0.5, 0.25), n_points: int = 20_000) -> dict:
    """Held-out residuals [mm] of the grid mapping for the config's distortion scaled down."""
    out = {}
    for scale in scales:
        cam = Camera.from_config(dataclasses.replace(
            cfg, distortion=tuple(float(k) * scale for k in cfg.distortion)))
        rng = np.random.default_rng(42)
        layout = GridLayout.centred(cfg.center)
        measured = synthetic_vertices(cam, layout, 0.1, rng)
        p, inside = _held_out(layout, n_points, rng)
        q = cam.project(p)
        out[f"distortion_x{scale:g}"] = {
            "normalized": _residuals(fit_grid(measured, layout).image_to_world(q), p, inside),
            "not_normalized": _residuals(fit_grid(measured, layout, normalize=False)
                                         .image_to_world(q), p, inside)}
    return out


def _held_out(layout: GridLayout, n: int, rng: np.random.Generator):
    """Random points of Π a quarter square inside the extended grid, and the measured-part mask."""
    m = layout.spacing / 4
    p = rng.uniform([layout.xs[0] + m, layout.ys[-1] + m], [layout.xs[-1] - m, layout.ys[0] - m],
                    (n, 2))
    inside = ((p[:, 0] >= layout.xs[layout.extra_left])
              & (p[:, 1] >= layout.ys[-1 - layout.extra_down]))
    return p, inside


def run(args: argparse.Namespace, progress_enabled: bool) -> dict:
    cam = Camera.from_config()
    rng = np.random.default_rng(42)
    bar = Progress("vision bench", 5, progress_enabled)
    detection = {}
    window_ms = {}
    for name in OBJECTS:
        app = appearance(name)
        frame = render_frame(cam, app, Pose(BENCH_POSITION, 0.7), rng=rng).image
        win = tracking_window(cam, app, cam.project(np.array(BENCH_POSITION)))
        full = _t(lambda f=frame, a=app: detect(f, cam, a), args.min_time)
        inwin = _t(lambda f=frame, a=app, w=win: detect(f, cam, a, window=w), args.min_time)
        inwin["cpu_ms"] = _cpu_ms(lambda f=frame, a=app, w=win: detect(f, cam, a, window=w))
        full["cpu_ms"] = _cpu_ms(lambda f=frame, a=app: detect(f, cam, a), calls=20)
        ok = detect(frame, cam, app).found and detect(frame, cam, app, window=win).found
        detection[name] = {"full_frame": full, "tracking_window": {**inwin, "window_px": win[2:]},
                           "found": ok}
        window_ms[name] = (inwin["best_ms"], inwin["median_ms"])
    bar.update()

    layout = GridLayout.centred((float(cam.origin[0]), float(cam.origin[1])))
    measured = synthetic_vertices(cam, layout, 0.1, rng)
    grid = fit_grid(measured, layout)
    grid_raw = fit_grid(measured, layout, normalize=False)
    cv = calibrate(cam, layout, measured, rng=rng)
    q1 = cam.project(np.array([[2.0, 0.3]]))
    qb = rng.uniform([250.0, 200.0], [1800.0, 900.0], (args.batch, 2))
    mappers: dict[str, Callable[[np.ndarray], object]] = {
               "camera_model": cam.image_to_world, "opencv_calibration": cv.camera.image_to_world,
               "grid_appendix_f": grid.image_to_world,
               "grid_appendix_f_newton": lambda q: grid.image_to_world(q, method="newton")}
    mapping = {}
    for name, fn in mappers.items():
        one = _t(lambda f=fn: f(q1), args.min_time)
        batch = timeit_per_call(functools.partial(fn, qb), min_time=args.min_time)
        mapping[name] = {"one_point_us": one["median_ms"] * 1e3,
                         "batched_per_point_us": batch["median_s"] / args.batch * 1e6,
                         "batch": args.batch}
    bar.update()

    p, inside = _held_out(layout, args.held_out, rng)
    q = cam.project(p)
    residuals = {"opencv_calibration": {**_residuals(cv.camera.image_to_world(q), p, inside),
                                        "calibrate_rms_px": cv.rms_px, "views": cv.n_views},
                 "grid_appendix_f": _residuals(grid.image_to_world(q), p, inside),
                 "grid_unnormalized_coefficients":
                     _residuals(grid_raw.image_to_world(q), p, inside),
                 "grid_vs_lens_strength": grid_vs_lens_strength(load_camera()),
                 "setup": {"vertex_noise_px": 0.1, "chessboard_noise_px": 0.1,
                           "held_out_points": args.held_out}}
    bar.update()

    out = {"setup": {"camera": "config/camera.toml", "position_m": BENCH_POSITION,
                     "frame_px": [cam.width, cam.height]},
           "detection_ms": detection, "image_to_world": mapping, "calibration_residuals": residuals}
    if args.accuracy_poses > 0:
        out["detection_accuracy"] = accuracy(cam, args.accuracy_poses, rng)
    bar.update()
    if args.no_estimation:
        out["estimation_note"] = "skipped (--no-estimation)"
    else:
        try:
            from wambat.bench._estimation import measure
        except ImportError as err:
            out["estimation_note"] = f"wambat.bench._estimation not available: {err}"
        else:
            est = measure(progress_enabled)
            out["estimation"] = est
            per_frame_ms = est["hybrid_update_per_frame"]["median_us"] / 1e3
            target = TARGET_PER_FRAME_S * 1e3
            out["per_frame_budget"] = {
                "target_ms": target,
                "estimation_update_median_ms": per_frame_ms,
                "note": "window detection (best / median of timeit runs) + the estimator's "
                        "median per-frame update",
                **{name: {"best_ms": best + per_frame_ms, "median_ms": med + per_frame_ms,
                          "median_within_target": med + per_frame_ms < target}
                   for name, (best, med) in window_ms.items()},
            }
    bar.update()
    bar.close()
    return out
