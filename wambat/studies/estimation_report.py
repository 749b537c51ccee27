"""Fig. 5-style report of the hybrid estimator on one synthetic flight, and the e_d/e_m figure.

`estimate_run` runs `HybridEstimator` over a synthetic flight (99 frames at 142 fps, as the
dumbbell flight of Fig. 5) and returns the per-frame estimates with summary errors;
`plot_estimate` draws estimated vs true position, velocity and spin with ±3σ bands, the
Fig. 5(a) construction (ω lines from the quadratic fits over the first 45 and 86 frames, and
difference quotients of the measured angles); `plot_coefficients` draws the online vs
offline e_d / e_m errors of `coefficients.coefficient_study`. PNG files via matplotlib (Agg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wambat.estimation.hybrid import Estimate, HybridEstimator, HybridSettings
from wambat.estimation.spin import constant_rate_filter, fit_spin, unwrap_angles, unwrap_to
from wambat.output import save_figure
from wambat.sim.synthetic import SyntheticFlight, synthetic_flight

__all__ = ["EstimateRun", "estimate_run", "plot_coefficients", "plot_estimate"]

FIG5_FRAMES = (45, 86)  # the two fits of Fig. 5(a)


@dataclass(frozen=True)
class EstimateRun:
    """One flight through the hybrid estimator."""

    object: str
    seed: int
    flight: SyntheticFlight
    estimates: list[Estimate]
    summary: dict


def _first(flags) -> int | None:
    idx = np.flatnonzero(np.asarray(flags))
    return None if idx.size == 0 else int(idx[0])


def estimate_run(object_name: str = "dumbbell", seed: int = 42, n_frames: int = 99,
                 settings: HybridSettings | None = None) -> EstimateRun:
    """Run the estimator (configured from wambat.config for `object_name`) on a seeded flight."""
    settings = settings or HybridSettings.from_config(object_name)
    fl = synthetic_flight(np.random.default_rng(seed), settings.ekf.e_d, settings.ekf.e_m,
                          n_frames=n_frames, object_name=object_name,
                          noise=settings.ekf.measurement_noise)
    if not settings.track_spin:  # the ping-pong ball: no angle measured (Section 8)
        fl = SyntheticFlight(**{**fl.__dict__, "angle": np.full(n_frames, math.nan)})
    est = HybridEstimator(settings)
    estimates = [est.update(fl.t[k], fl.z[k], None if not settings.track_spin else fl.angle[k])
                 for k in range(n_frames)]
    ok = np.array([e.initialized for e in estimates])
    pos = np.array([e.position for e in estimates])
    vel = np.array([e.velocity for e in estimates])
    conv = _first([e.converged for e in estimates])
    after = slice(conv if conv is not None else n_frames, n_frames)
    perr = np.linalg.norm(pos - fl.p, axis=1)
    verr = np.linalg.norm(vel - fl.v, axis=1)
    perr_rms = float(np.sqrt(np.mean(perr[after] ** 2)))
    verr_rms = float(np.sqrt(np.mean(verr[after] ** 2)))
    last = estimates[-1]
    summary = {
        "object": object_name, "seed": seed, "frames": n_frames, "fps": 142.0,
        "initialized_at_frame": None if not ok.any() else int(np.argmax(ok)) + 1,
        "converged_at_frame": None if conv is None else conv + 1,
        "converged_at_time_s": None if conv is None else float(fl.t[conv]),
        "position_error_mm": {"final": float(perr[-1] * 1e3),
                              "rms_after_convergence": perr_rms * 1e3},
        "velocity_error_cm_s": {"final": float(verr[-1] * 1e2),
                                "rms_after_convergence": verr_rms * 1e2},
        "final_sigma": {"position_mm": (last.position_sigma * 1e3).tolist(),
                        "velocity_cm_s": (last.velocity_sigma * 1e2).tolist()},
        "counters": last.counters, "spin_counters": last.spin_counters,
        "angle_sigma_rad": settings.angle_sigma,
    }
    if settings.ekf.estimate_coefficients:
        summary["coefficients_online"] = {"e_d": last.e_d, "e_m": last.e_m,
                                          "sigma": list(last.coefficient_sigma),
                                          "true": [fl.e_d, fl.e_m]}
    if settings.track_spin:
        om = np.array([e.omega for e in estimates])
        summary["omega_error_rad_s"] = {"final": float(om[-1] - fl.omega[-1]),
                                        "rms_after_convergence": float(np.sqrt(np.nanmean(
                                            (om[after] - fl.omega[after]) ** 2)))}
        summary["theta_error_deg"] = {"final": math.degrees(last.theta - fl.theta[-1])}
        a, b = FIG5_FRAMES
        if n_frames >= b:
            fit = fit_spin(fl.t[:a], fl.angle[:a], sigma=settings.angle_sigma)
            th, w, _, _ = fit.at(fl.t[b - 1])
            summary["fig5_fit45_at_frame86"] = {
                "omega_error_rad_s": float(w - fl.omega[b - 1]),
                "theta_error_deg": math.degrees(float(unwrap_to(th, fl.theta[b - 1]))
                                                - fl.theta[b - 1])}
    return EstimateRun(object_name, seed, fl, estimates, summary)


def settings_sigma(run: EstimateRun) -> float:
    """The angle noise σ_θ [rad] the run's estimator assumed."""
    return run.summary["angle_sigma_rad"]


def _band(ax, t, value, sigma, color, label):
    ax.plot(t, value, color=color, lw=1.2, label=label)
    ax.fill_between(t, -3 * sigma, 3 * sigma, color=color, alpha=0.15, lw=0)


def plot_estimate(run: EstimateRun, path: str | Path) -> Path:
    """Write the 3 × 2 Fig. 5-style figure of `run` to `path` (PNG); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fl, est = run.flight, run.estimates
    t = fl.t
    pos = np.array([e.position for e in est])
    vel = np.array([e.velocity for e in est])
    psig = np.array([e.position_sigma for e in est])
    vsig = np.array([e.velocity_sigma for e in est])
    conv = run.summary["converged_at_frame"]
    fig, axes = plt.subplots(3, 2, figsize=(13, 12))
    title = (f"Hybrid estimator, synthetic {run.object} flight (seed {run.seed}, "
             f"{t.size} frames at 142 fps, R = 1.11e-5 m²)")
    fig.suptitle(title, fontsize=13)

    ax = axes[0, 0]
    ax.plot(fl.z[:, 0], fl.z[:, 1], ".", ms=3, color="0.6", label="measured p")
    ax.plot(fl.p[:, 0], fl.p[:, 1], "k-", lw=1, label="true p")
    ax.plot(pos[:, 0], pos[:, 1], "r-", lw=1, label="EKF estimate")
    ax.set(xlabel="x [m]", ylabel="y [m]", title="(a) trajectory in Π")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)

    ax = axes[0, 1]
    _band(ax, t, (pos[:, 0] - fl.p[:, 0]) * 1e3, psig[:, 0] * 1e3, "tab:blue", "x error")
    _band(ax, t, (pos[:, 1] - fl.p[:, 1]) * 1e3, psig[:, 1] * 1e3, "tab:orange", "y error")
    ax.set(xlabel="t [s]", ylabel="[mm]", title="(b) position error with ±3σ bands", ylim=(-8, 8))
    ax.legend(fontsize=8)

    ax = axes[1, 0]
    for i, (c, n) in enumerate((("tab:blue", "v_x"), ("tab:orange", "v_y"))):
        ax.plot(t, fl.v[:, i], color=c, lw=2.5, alpha=0.35, label=f"true {n}")
        ax.plot(t, vel[:, i], color=c, lw=1, label=f"estimated {n}")
    ax.set(xlabel="t [s]", ylabel="[m/s]", title="(c) velocity")
    ax.set_ylim(np.nanmin(fl.v) - 1, np.nanmax(fl.v) + 1)
    ax.legend(fontsize=8, ncol=2)

    ax = axes[1, 1]
    _band(ax, t, (vel[:, 0] - fl.v[:, 0]) * 1e2, vsig[:, 0] * 1e2, "tab:blue", "v_x error")
    _band(ax, t, (vel[:, 1] - fl.v[:, 1]) * 1e2, vsig[:, 1] * 1e2, "tab:orange", "v_y error")
    ax.set(xlabel="t [s]", ylabel="[cm/s]", title="(d) velocity error with ±3σ bands",
           ylim=(-10, 10))
    ax.legend(fontsize=8)

    ax, ax2 = axes[2, 0], axes[2, 1]
    if run.summary["spin_counters"].accepted > 0:
        om = np.array([e.omega for e in est])
        osig = np.array([e.omega_sigma for e in est])
        th = np.array([e.theta for e in est])
        tsig = np.array([e.theta_sigma for e in est])
        meas = unwrap_angles(fl.angle)
        ax.plot(0.5 * (t[1:] + t[:-1]), np.diff(meas) / np.diff(t), color="0.7", lw=0.8,
                label="difference quotients of measured θ")
        for m, c in zip(FIG5_FRAMES, ("tab:green", "tab:purple"), strict=False):
            fit = fit_spin(t[:m], fl.angle[:m])
            w = fit.predict(t).omega
            ax.plot(t[:m], w[:m], color=c, lw=1.5, label=f"d/dt of quadratic fit, frames 1-{m}")
            ax.plot(t[m - 1:], w[m - 1:], color=c, lw=1.5, ls="--")
        _, w_kf, _ = constant_rate_filter(t, meas, settings_sigma(run))
        ax.plot(t, w_kf, color="tab:brown", lw=1, ls="-.",
                label="Kalman filter with dω/dt = 0 (Sec. 3.2's second EKF)")
        ax.plot(t, fl.omega, "k-", lw=1, label="true ω")
        ax.plot(t, om, "r-", lw=1, label="online estimate")
        ax.fill_between(t, om - 3 * osig, om + 3 * osig, color="r", alpha=0.12, lw=0)
        ax.set(xlabel="t [s]", ylabel="ω_o [rad/s]", title="(e) angular velocity (cf. Fig. 5(a))")
        lim = np.nanmax(np.abs(fl.omega))
        ax.set_ylim(np.sign(fl.omega[0]) * lim - 6, np.sign(fl.omega[0]) * lim + 6)
        ax.legend(fontsize=7, loc="lower left")
        _band(ax2, t, np.degrees(th - fl.theta), np.degrees(tsig), "tab:red", "θ_o error")
        ax2.set(xlabel="t [s]", ylabel="[deg]", title="(f) rotation angle error with ±3σ band",
                ylim=(-6, 6))
        ax2.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no spin tracked for this object\n(the ping-pong ball, Section 8)",
                ha="center", va="center", transform=ax.transAxes)
        nis = np.array([e.nis for e in est])
        ax2.plot(t, nis, ".", ms=3, label="NIS per frame")
        ax2.axhline(2.0, color="k", lw=0.8, label="E[NIS] = 2")
        ax2.set(xlabel="t [s]", title="(f) normalized innovation squared")
        ax2.legend(fontsize=8)
    if conv is not None:
        for a in (axes[0, 1], axes[1, 1], axes[1, 0], axes[2, 0], axes[2, 1]):
            a.axvline(t[conv - 1], color="k", ls=":", lw=1)
        axes[0, 1].text(t[conv - 1], 7.2, f" converged (frame {conv})", fontsize=8)
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    path = save_figure(fig, path, dpi=110)  # through a temporary name: nothing half-written
    plt.close(fig)
    return path


def plot_coefficients(study: dict, path: str | Path) -> Path:
    """Median |error| of e_d (relative) and e_m (absolute) vs frames, per object and method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    objects = list(study)
    fig, axes = plt.subplots(2, len(objects), figsize=(4.5 * len(objects), 7.5), squeeze=False)
    styles = {"online": ("r", "o", "online: augmented EKF"),
              "offline_105": ("tab:blue", "s", "offline (105) on closed form, true v⁽⁰⁾, ω"),
              "offline_nls": ("tab:green", "^", "offline nonlinear LS on (35)")}
    for j, name in enumerate(objects):
        d = study[name]
        n = d["frames"]
        for m, (c, mk, label) in styles.items():
            if m not in d:
                continue
            ed = [s["median"] * 100 for s in d[m]["e_d_rel"]]
            axes[0, j].plot(n, ed, marker=mk, color=c, label=label)
            em = d[m]["e_m_abs"]
            if all(s is not None for s in em):
                axes[1, j].plot(n, [s["median"] for s in em], marker=mk, color=c, label=label)
        axes[0, j].set(title=f"{name}: e_d = {d['e_d_true']}", xlabel="frames",
                       ylabel="median |e_d error| [%]", yscale="log")
        axes[1, j].set(title=f"{name}: e_m = {d['e_m_true']}", xlabel="frames",
                       ylabel="median |e_m error|")
        if all(s is None for s in d["online"]["e_m_abs"]):
            axes[1, j].text(0.5, 0.5, "e_m not observable: ω = 0", ha="center",
                            transform=axes[1, j].transAxes)
        for a in axes[:, j]:
            a.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    path = save_figure(fig, path, dpi=110)  # through a temporary name: nothing half-written
    plt.close(fig)
    return path

