"""Numerical integration of the impact in the normal impulse I_n: the reference for `solve`.

Independent of the closed form's case analysis: it integrates, with RK4 steps in
I_n over many rows at once, the state (I, v, E, G, D_f) in world coordinates,

    dI/dI_n = n + r t,   dv/dI_n = W dI/dI_n  (eq. 4),   dE/dI_n = dG/dI_n = -v_n  (eq. 9),
    dD_f/dI_n = -r v_t   (friction work, = mu |v_t| while slipping),

and decides the contact mode from the simulated state by Coulomb's law alone:
while v_t != 0 the rate is r = -mu sign(v_t); when v_t reaches 0 the rate needed to
keep it there is r = -(t^T W n)/(t^T W t), taken if |r| <= mu (stick), else the
contact slips in the direction v_t then moves. Events (v_t = 0, v_n = 0, E = 0 or
I_n = (1 + e) I_nc) are located by bisection on the step (60 halvings). E is the
contact energy (Stronge: scaled by e^2 at the end of compression); G = -int v_n dI_n
is never scaled (the energy lost by restitution at the end).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wambat.errors import NumericalError
from wambat.model.impact.closed_form import _hypothesis

__all__ = ["ReferenceBatch", "integrate_batch"]

BISECTIONS = 60  # halvings of a step to locate an event (to 1e-18 of the step)
COMPRESSION, RESTITUTION, DONE = 0, 1, 2


@dataclass(frozen=True)
class ReferenceBatch:
    """Integrated impacts over N rows (flattened batch); fields as in `ImpactBatch`."""

    impulse: np.ndarray  # (N, 2)
    v_after: np.ndarray  # (N, 2)
    sequence: np.ndarray  # (N,) index into SEQUENCES
    final_mode: np.ndarray  # (N,) index into FINAL_MODES
    I_nc: np.ndarray
    I_ns: np.ndarray  # inf if v_t never vanished
    I_nr: np.ndarray
    dissipated_friction: np.ndarray
    dissipated_restitution: np.ndarray  # G at the end, -int v_n dI_n
    max_rate_ratio: np.ndarray  # (N,) max |dI_t/dI_n| / mu seen (friction cone check)
    steps: int  # number of integration steps taken (the slowest row)


def _rhs(y, r, W, n, t):
    """Derivative of y = (I_x, I_y, v_x, v_y, E, G, D_f) with respect to I_n; (N, 7)."""
    dI = n + r[:, None] * t
    dv = np.einsum("kij,kj->ki", W, dI)
    vn = np.einsum("ki,ki->k", n, y[:, 2:4])
    vt = np.einsum("ki,ki->k", t, y[:, 2:4])
    return np.concatenate((dI, dv, -vn[:, None], -vn[:, None], (-r * vt)[:, None]), axis=1)


def _rk4(y, h, r, W, n, t):
    k1 = _rhs(y, r, W, n, t)
    k2 = _rhs(y + 0.5 * h[:, None] * k1, r, W, n, t)
    k3 = _rhs(y + 0.5 * h[:, None] * k2, r, W, n, t)
    k4 = _rhs(y + h[:, None] * k3, r, W, n, t)
    return y + h[:, None] / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _after_zero(W, n, t, mu):
    """Contact rate r and slip direction once v_t = 0, by Coulomb's law (stick if possible)."""
    Wt = np.einsum("kij,kj->ki", W, t)
    tWt = np.einsum("ki,ki->k", t, Wt)
    tWn = np.einsum("ki,ki->k", n, Wt)
    need = -tWn / tWt  # keeps dv_t/dI_n = 0
    stick = np.abs(need) <= mu
    direction = np.where(tWn - mu * tWt > 0.0, 1.0, -1.0)  # where v_t heads when slipping
    return np.where(stick, need, -direction * mu), stick, np.where(stick, 0.0, direction)


def integrate_batch(W: ArrayLike, n: ArrayLike, v: ArrayLike, mu: ArrayLike, e: ArrayLike,
                    hypothesis: str = "stronge", *, first_step: float = 1e-2,
                    growth: float = 1.25, max_relative_step: float = 0.05,
                    max_steps: int = 200_000) -> ReferenceBatch:
    """Integrate impacts numerically (valid input assumed: see `solve` for the rules).

    W (..., 2, 2), n (..., 2), v (..., 2), mu (...), e (...) broadcast and are
    flattened to N rows. Steps start at first_step * |v_n^-| / (n^T W n), grow by
    `growth` and never exceed max_relative_step * (I_n + |v_n^-| / (n^T W n)).
    """
    _hypothesis(hypothesis)
    stronge = hypothesis == "stronge"
    W, n, v, mu, e = np.broadcast_arrays(np.asarray(W, float), np.asarray(n, float)[..., None],
                                         np.asarray(v, float)[..., None],
                                         np.asarray(mu, float)[..., None, None],
                                         np.asarray(e, float)[..., None, None])
    W = W.reshape(-1, 2, 2)
    n, v = n[..., 0].reshape(-1, 2), v[..., 0].reshape(-1, 2)
    mu, e = mu[..., 0, 0].reshape(-1), e[..., 0, 0].reshape(-1)
    N = len(mu)
    t = np.stack((n[:, 1], -n[:, 0]), axis=1)
    y = np.zeros((N, 7))
    y[:, 2:4] = v
    In = np.zeros(N)
    vt0 = np.einsum("ki,ki->k", t, v)
    sg = np.sign(vt0)  # direction of slip (0 while sticking)
    r = -sg * mu
    stick = np.zeros(N, bool)
    zero = vt0 == 0.0
    r0, stick0, sg0 = _after_zero(W, n, t, mu)
    r, stick, sg = np.where(zero, r0, r), zero & stick0, np.where(zero, sg0, sg)
    I_ns = np.where(zero, 0.0, np.inf)
    I_nc, I_nr = np.full(N, np.nan), np.full(N, np.nan)
    phase = np.full(N, COMPRESSION)
    scale = -np.einsum("ki,ki->k", n, v) / np.einsum("ki,kij,kj->k", n, W, n)
    h = first_step * scale
    rate = np.abs(r)
    steps = 0
    while np.any(phase != DONE):
        if steps >= max_steps:
            raise NumericalError(f"reference integration did not finish in {max_steps} steps")
        steps += 1
        k = np.nonzero(phase != DONE)[0]
        Wk, nk, tk, rk = W[k], n[k], t[k], r[k]

        def events(yk, Ink, k=k, nk=nk, tk=tk):
            """Event functions (rows, 3): sg v_t, -v_n / E / I_n target, inf if unarmed."""
            vn = np.einsum("ki,ki->k", nk, yk[:, 2:4])
            vt = np.einsum("ki,ki->k", tk, yk[:, 2:4])
            g = np.full((len(k), 2), np.inf)
            g[:, 0] = np.where(~stick[k] & (sg[k] != 0.0), sg[k] * vt, np.inf)
            comp = phase[k] == COMPRESSION
            end = yk[:, 4] if stronge else (1.0 + e[k]) * I_nc[k] - Ink
            g[:, 1] = np.where(comp, -vn, end)
            return g

        g0 = events(y[k], In[k])
        armed = g0 > 0.0
        y1 = _rk4(y[k], h[k], rk, Wk, nk, tk)
        g1 = events(y1, In[k] + h[k])
        hit = np.any(armed & (g1 <= 0.0), axis=1)
        tau = np.ones(len(k))
        if np.any(hit):
            j = np.nonzero(hit)[0]
            lo, hi = np.zeros(len(j)), np.ones(len(j))
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                ym = _rk4(y[k[j]], mid * h[k[j]], rk[j], Wk[j], nk[j], tk[j])
                gm = events(ym, In[k[j]] + mid * h[k[j]], k[j], nk[j], tk[j])
                crossed = np.any(armed[j] & (gm <= 0.0), axis=1)
                hi, lo = np.where(crossed, mid, hi), np.where(crossed, lo, mid)
            tau[j] = hi
            y1[j] = _rk4(y[k[j]], hi * h[k[j]], rk[j], Wk[j], nk[j], tk[j])
            g1[j] = events(y1[j], In[k[j]] + hi * h[k[j]], k[j], nk[j], tk[j])
        y[k] = y1
        In[k] += tau * h[k]
        fired = armed & (g1 <= 0.0)
        slip_zero = k[fired[:, 0]]  # v_t reached 0: Coulomb decides stick or slip
        if len(slip_zero):
            I_ns[slip_zero] = np.minimum(I_ns[slip_zero], In[slip_zero])
            rz, sz, dz = _after_zero(W[slip_zero], n[slip_zero], t[slip_zero], mu[slip_zero])
            r[slip_zero], stick[slip_zero], sg[slip_zero] = rz, sz, dz
            rate[slip_zero] = np.maximum(rate[slip_zero], np.abs(rz))
        second = fired[:, 1]
        ended_comp = k[second & (phase[k] == COMPRESSION)]
        ended_rest = k[second & (phase[k] == RESTITUTION)]
        I_nc[ended_comp] = In[ended_comp]
        phase[ended_comp] = RESTITUTION
        if stronge:
            y[ended_comp, 4] *= e[ended_comp] ** 2  # Stronge: e^2 E_c remains
            ended_rest = np.concatenate((ended_rest, ended_comp[y[ended_comp, 4] <= 0.0]))
        else:
            ended_rest = np.concatenate((ended_rest, ended_comp[e[ended_comp] == 0.0]))
        I_nr[ended_rest] = In[ended_rest]
        phase[ended_rest] = DONE
        grow = ~hit
        h[k] = np.where(grow, np.minimum(h[k] * growth, max_relative_step * (In[k] + scale[k])),
                        h[k])
    seq = np.where(I_ns <= I_nc, 1, np.where(I_ns <= I_nr, 2, 0))
    reversed_ = (sg != np.sign(vt0)) & (vt0 != 0.0) & ~stick
    mode = np.where(stick, 1, np.where(reversed_, 2, 0))
    return ReferenceBatch(impulse=y[:, 0:2], v_after=y[:, 2:4], sequence=seq, final_mode=mode,
                          I_nc=I_nc, I_ns=I_ns, I_nr=I_nr, dissipated_friction=y[:, 6],
                          dissipated_restitution=y[:, 5],
                          max_rate_ratio=np.where(mu > 0, rate / np.where(mu > 0, mu, 1.0), 0.0),
                          steps=steps)
