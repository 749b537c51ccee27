"""The referee: dense sampling of any joint trajectory against its limits.

`dense_check(trajectory, limits)` samples anything with `.sample(s)` (and `.duration`) at a rate
of at least 10 kHz plus both endpoints, takes the jerk from `.jerk(s)` or, when that returns
None, by finite differences of the acceleration, and reports for each limit (angle, velocity,
acceleration, jerk, and torque through an optional callback) the extreme values, when they
occur and the worst violation. It shares no formula with the generators: it only evaluates
the trajectory. Around each sampled extreme it resamples the neighbouring interval finely and
fits a parabola, so smooth extremes between samples are found to ~1e-10 rather than the
~θ''·Δs²/8 of plain sampling (this needs `.sample` to accept per-element times, shape
batch + (m,); otherwise only the parabola through the coarse samples is used).

Used for every generator (eq. (60) and the jerk/torque limits) and later for the arm server.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.trajectory.base import JointLimits, Trajectory
from wambat.validate import non_negative, positive

__all__ = ["MIN_RATE_HZ", "LimitReport", "DenseCheckReport", "dense_check"]

MIN_RATE_HZ = 10_000.0   # the slowest sampling allowed [Hz]
REFINE_POINTS = 33       # samples of each fine pass around a coarse extreme
REFINE_LEVELS = 3        # fine passes, each zooming in (REFINE_POINTS − 1)/2 times
INTERIOR_PEAKS = 2       # interior local maxima of the samples refined (a quartic has ≤ 2)

TorqueFn = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class LimitReport:
    """Extremes of one quantity against its range (arrays of the trajectory's batch shape).

    min, max: extreme values; t_min, t_max: when [s from t_a]; violation: how far the worse
    side lies outside [lo, hi] (0 inside); t_violation: when it occurs (NaN when inside).
    """

    name: str
    lo: float
    hi: float
    min: np.ndarray
    max: np.ndarray
    t_min: np.ndarray
    t_max: np.ndarray
    violation: np.ndarray
    t_violation: np.ndarray


@dataclass(frozen=True)
class DenseCheckReport:
    """Per-limit reports; `ok` where every violation ≤ tol; `samples` per trajectory."""

    limits: dict[str, LimitReport]
    ok: np.ndarray
    tol: float
    samples: int
    rate_hz: float

    def worst(self) -> tuple[str, float]:
        """Name and size of the largest violation over the whole batch."""
        name = max(self.limits, key=lambda k: float(np.max(self.limits[k].violation)))
        return name, float(np.max(self.limits[name].violation))


def _vertex(f0, f1, f2, h):
    """Offset and value of the extreme of the parabola through (−h, f0), (0, f1), (h, f2)."""
    curv = f0 - 2.0 * f1 + f2
    with np.errstate(all="ignore"):
        delta = np.where(curv != 0.0, 0.5 * h * (f0 - f2) / curv, 0.0)
        value = f1 - 0.125 * (f0 - f2) ** 2 / np.where(curv != 0.0, curv, 1.0)
    usable = (curv != 0.0) & (np.abs(delta) <= h)
    return np.where(usable, delta, 0.0), np.where(usable, value, f1)


def _refine(j: np.ndarray, s: np.ndarray, sign: float, fine: Callable):
    """Zoom into the window [s[j−1], s[j+1]] REFINE_LEVELS times; best value and its time."""
    lo, hi = s[j - 1], s[j + 1]
    grid = np.linspace(0.0, 1.0, REFINE_POINTS)
    for _ in range(REFINE_LEVELS):
        times = lo[..., None] + (hi - lo)[..., None] * grid          # per element (..., K)
        fv = sign * fine(times)
        k_best = np.argmax(fv, axis=-1)
        fine_best = np.take_along_axis(fv, k_best[..., None], axis=-1)[..., 0]
        t_fine = np.take_along_axis(times, k_best[..., None], axis=-1)[..., 0]
        k = np.clip(k_best, 1, REFINE_POINTS - 2)
        lo = np.take_along_axis(times, (k - 1)[..., None], axis=-1)[..., 0]
        hi = np.take_along_axis(times, (k + 1)[..., None], axis=-1)[..., 0]
    f0, f1, f2 = (np.take_along_axis(fv, (k + d)[..., None], axis=-1)[..., 0] for d in (-1, 0, 1))
    delta, value = _vertex(f0, f1, f2, (hi - lo) / 2.0)
    t_ref = np.where(fine_best > value, t_fine, 0.5 * (lo + hi) + delta)
    return np.maximum(value, fine_best), t_ref


def _sampled(values: np.ndarray, s: np.ndarray, sign: float):
    """Largest sampled value of sign·values and its time."""
    i = np.argmax(values, axis=-1) if sign > 0 else np.argmin(values, axis=-1)
    return np.take_along_axis(values, i[..., None], axis=-1)[..., 0], s[i]


def _extreme(values: np.ndarray, s: np.ndarray, sign: float, fine: Callable | None):
    """Largest value of sign·values along the last axis, refined; returns (value, time).

    Windows refined: the two at the ends (an extreme just inside an end hides between the
    end sample and the next) and those of the INTERIOR_PEAKS highest interior local maxima of
    the samples (an extreme between samples may exceed the best sample by up to f″·h²/8).
    """
    n = values.shape[-1]
    i = np.argmax(values, axis=-1) if sign > 0 else np.argmin(values, axis=-1)
    best = sign * np.take_along_axis(values, i[..., None], axis=-1)[..., 0]
    t_best = s[i]
    if fine is None and n < 3:
        return sign * best, t_best
    d = np.diff(values, axis=-1) * sign
    inner = sign * values[..., 1:-1]
    peaks = np.where((d[..., :-1] >= 0.0) & (d[..., 1:] <= 0.0), inner, -np.inf)
    windows = [np.full(i.shape, 1), np.full(i.shape, n - 2)]
    for _ in range(INTERIOR_PEAKS):
        p = np.argmax(peaks, axis=-1)
        windows.append(p + 1)
        np.put_along_axis(peaks, p[..., None], -np.inf, axis=-1)
    for j in windows:
        if fine is not None:
            value, t_ref = _refine(j, s, sign, fine)
        else:
            f0, f1, f2 = (sign * np.take_along_axis(values, (j + k)[..., None], axis=-1)[..., 0]
                          for k in (-1, 0, 1))
            delta, value = _vertex(f0, f1, f2, s[1] - s[0])
            t_ref = s[j] + delta
        better = value > best
        best = np.where(better, value, best)
        t_best = np.where(better, t_ref, t_best)
    return sign * best, t_best


def dense_check(trajectory: Trajectory, limits: JointLimits, rate_hz: float = 20_000.0,
             torque: TorqueFn | None = None, tol: float = 0.0,
             refine: bool = True) -> DenseCheckReport:
    """Sample `trajectory` densely and report the worst violation of each limit.

    trajectory: anything with `.duration` [s] and `.sample(s) -> (angle, velocity,
    acceleration)` (batch + s.shape), optionally `.jerk(s)`; limits: the joint's ranges;
    rate_hz ≥ 10 kHz; torque(s, angle, velocity, acceleration) -> torque [N·m] of this joint
    (optional); tol: slack for `ok`; refine: resample around each extreme.
    """
    rate_hz = positive("rate_hz", rate_hz)
    if rate_hz < MIN_RATE_HZ:
        raise InputError(f"rate_hz = {rate_hz!r} must be >= {MIN_RATE_HZ:g}")
    tol = non_negative("tol", tol)
    duration = positive("trajectory.duration", float(trajectory.duration))
    n = int(np.ceil(duration * rate_hz)) + 1
    s = np.linspace(0.0, duration, n)              # includes both endpoints exactly
    angle, velocity, acceleration = trajectory.sample(s)
    jerk_fn = getattr(trajectory, "jerk", None)
    given_jerk = jerk_fn(s) if jerk_fn is not None else None
    jerk = given_jerk if given_jerk is not None else np.gradient(acceleration, s, axis=-1)

    def fine_of(index: int) -> Callable | None:
        if not refine:
            return None

        def fn(times: np.ndarray) -> np.ndarray:
            return trajectory.sample(times)[index]
        return fn

    quantities = {"angle": (angle, fine_of(0)), "velocity": (velocity, fine_of(1)),
                  "acceleration": (acceleration, fine_of(2)),
                  "jerk": (jerk, None)}
    if torque is not None:
        quantities["torque"] = (np.asarray(torque(s, angle, velocity, acceleration)), None)
    reports = {}
    ok = np.ones(np.shape(angle)[:-1], dtype=bool)
    for name, (values, fine) in quantities.items():
        lo, hi = (float(v) for v in getattr(limits, name))
        if name in ("jerk", "torque"):     # the samples themselves (no smooth extremes)
            vmax, tmax = _sampled(values, s, 1.0)
            vmin, tmin = _sampled(values, s, -1.0)
        else:
            try:
                vmax, tmax = _extreme(values, s, 1.0, fine)
                vmin, tmin = _extreme(values, s, -1.0, fine)
            except ValueError:   # .sample does not take per-element times: coarse parabola
                vmax, tmax = _extreme(values, s, 1.0, None)
                vmin, tmin = _extreme(values, s, -1.0, None)
        over, under = vmax - hi, lo - vmin
        violation = np.maximum(np.maximum(over, under), 0.0)
        t_violation = np.where(violation > 0.0, np.where(over >= under, tmax, tmin), np.nan)
        reports[name] = LimitReport(name, lo, hi, vmin, vmax, tmin, tmax, violation,
                                    t_violation)
        ok &= violation <= tol
    return DenseCheckReport(reports, ok, float(tol), n, rate_hz)
