"""The warm MPC cycle's exact post-processing as compiled loops (numba).

The NumPy reference of the work around OSQP in a warm re-plan (the primal-dual warm start
`warm_start.terminal_step`, the exact rebuild of the swing from OSQP's jerks
`spline.swing_knots` with `spline.correct_terminal`, the exact segment check
`spline.spline_violations`) is about 100 small array operations over 2 × 300 values (its cost
against OSQP's: docs/trajectory-dynamics.md). Here each is one pass over the segments, with the
same closed forms in the same order (results equal the NumPy reference to rounding; tested
in `tests/trajectory/mpc/test_mpc.py`). Compiled on first use and cached on disk (`cache=True`);
`available()` tells whether numba imports (else the callers use the NumPy reference).
"""

from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:   # the NumPy reference is used instead
    numba = None  # type: ignore[assignment]   # `available()` is then False

__all__ = ["available", "box_bounds", "clip_bounds", "moved_start", "open_pins",
           "rebuild", "rebuild_checked", "sample", "sample_knots", "state_and_deviation",
           "state_at", "swing_torques", "terminal_step", "torque_check", "torque_sample_times",
           "unpack_solution", "violations", "warm_vectors"]


def available() -> bool:
    """Whether numba imports (else the NumPy reference is used)."""
    return numba is not None


def _jit(fn):
    if numba is None:
        return fn
    return numba.njit(cache=True, error_model="numpy")(fn)


@_jit
def _integrate_into(out, k, th0, om0, alpha, lengths):
    """out[k] (N, 3) ← θ, θ̇ integrated exactly from (th0, om0) and θ̈ alpha (N,) at knots
    with the segment lengths (N − 1,) (as `mpc.integrate`)."""
    n_knots = alpha.shape[0]
    s_om = 0.0
    s_th = 0.0
    out[k, 0, 0] = th0
    out[k, 0, 1] = om0
    out[k, 0, 2] = alpha[0]
    omega_prev = om0
    for i in range(n_knots - 1):
        h = lengths[i]
        a0 = alpha[i]
        a1 = alpha[i + 1]
        s_om += h * (a0 + a1) / 2
        s_th += h * omega_prev + h**2 * (a0 / 3 + a1 / 6)
        omega_prev = om0 + s_om
        out[k, i + 1, 0] = th0 + s_th
        out[k, i + 1, 1] = omega_prev
        out[k, i + 1, 2] = a1


@_jit
def _solve3(a, r):
    """x with a x = r for a symmetric positive definite 3 × 3 a (Cholesky)."""
    l00 = np.sqrt(a[0, 0])
    l10 = a[1, 0] / l00
    l20 = a[2, 0] / l00
    l11 = np.sqrt(a[1, 1] - l10 * l10)
    l21 = (a[2, 1] - l20 * l10) / l11
    l22 = np.sqrt(a[2, 2] - l20 * l20 - l21 * l21)
    y0 = r[0] / l00
    y1 = (r[1] - l10 * y0) / l11
    y2 = (r[2] - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return x0, x1, x2


@_jit
def rebuild(start, alpha_s, jerks, spacing, h0, target):
    """(K, N, 3) knots of the swing from t_a, as `mpc.swing_knots` with a terminal state.

    start: (K, 3) state at t_a; alpha_s: (K,) θ̈ at the first knot s; jerks: (K, n) OSQP's
    jerks on the intervals s..M−1; spacing: Δ; h0: the lead-in [s] (0: none); target:
    (K, 2) the terminal (φ, ω). θ̈ from the jerks, moved onto the target by the least-norm
    jerk change that keeps the terminal θ̈ and the first θ̈ (and the lead-in's), then θ, θ̇
    integrated exactly. N = n + 1 (+ 1 with a lead-in).
    """
    k_joints, n = jerks.shape
    lead = 1 if h0 > 0 else 0
    n_knots = n + 1 + lead
    fixed = 1 + lead
    lengths = np.full(n_knots - 1, spacing)
    if lead:
        lengths[0] = h0
    t = np.zeros(n_knots)
    for i in range(n_knots - 1):
        t[i + 1] = t[i] + lengths[i]
    tau = t[n_knots - 1]
    # g: effect of θ̈ at each knot on the terminal (θ, θ̇, θ̈); then its suffix sums
    g = np.zeros((3, n_knots))
    for i in range(n_knots - 1):
        h = lengths[i]
        g[1, i] += h / 2
        g[1, i + 1] += h / 2
        g[0, i] += (tau - t[i]) * h / 2 - h**2 / 6
        g[0, i + 1] += (tau - t[i]) * h / 2 - h**2 / 3
    g[2, n_knots - 1] = 1.0
    for c in range(3):
        for i in range(n_knots - 2, -1, -1):
            g[c, i] += g[c, i + 1]
    n_free = n_knots - fixed
    gg = np.zeros((3, n_free))
    for c in range(3):
        for q in range(n_free):
            gg[c, q] = g[c, q + fixed] * lengths[q + fixed - 1]
    gram = gg @ gg.T
    out = np.empty((k_joints, n_knots, 3))
    alpha = np.empty(n_knots)
    resid = np.zeros(3)
    for k in range(k_joints):
        if lead:
            alpha[0] = start[k, 2]
        acc = 0.0
        alpha[lead] = alpha_s[k]
        for i in range(n):
            acc += jerks[k, i] * spacing
            alpha[lead + 1 + i] = alpha_s[k] + acc
        _integrate_into(out, k, start[k, 0], start[k, 1], alpha, lengths)
        resid[0] = target[k, 0] - out[k, n_knots - 1, 0]
        resid[1] = target[k, 1] - out[k, n_knots - 1, 1]
        resid[2] = 0.0
        x0, x1, x2 = _solve3(gram, resid)
        acc = 0.0
        for q in range(n_free):
            step = x0 * gg[0, q] + x1 * gg[1, q] + x2 * gg[2, q]
            acc += step * lengths[q + fixed - 1]
            alpha[q + fixed] += acc
        _integrate_into(out, k, start[k, 0], start[k, 1], alpha, lengths)
    return out


@_jit
def _outside(v, lo, hi, tol):
    return not (lo - tol <= v <= hi + tol)    # NaN is outside


@_jit
def violations(knots, lengths, lo, hi, tol):
    """(K,) `Violation` flags (ANGLE 1, VELOCITY 2, ACCELERATION 4, JERK 8) of the jerk
    splines knots (K, N, 3) with segment lengths (N − 1,) against lo, hi (4, K) (θ, θ̇, θ̈,
    jerk), as `mpc.spline_violations`: every knot, θ̇'s extremum where θ̈ = 0 and θ's
    extrema at the real roots of the quadratic θ̇ inside each segment."""
    k_joints, n_knots, _ = knots.shape
    flags = np.zeros(k_joints, dtype=np.int64)
    for k in range(k_joints):
        f = 0
        for i in range(n_knots):
            if _outside(knots[k, i, 0], lo[0, k], hi[0, k], tol):
                f |= 1
            if _outside(knots[k, i, 1], lo[1, k], hi[1, k], tol):
                f |= 2
            if _outside(knots[k, i, 2], lo[2, k], hi[2, k], tol):
                f |= 4
        for i in range(n_knots - 1):
            h = lengths[i]
            th = knots[k, i, 0]
            om = knots[k, i, 1]
            al = knots[k, i, 2]
            j = (knots[k, i + 1, 2] - al) / h
            if _outside(j, lo[3, k], hi[3, k], tol):
                f |= 8
            if j != 0:
                tv = -al / j
                if tv > 0 and tv < h and _outside(om + al * tv + j * tv**2 / 2,
                                                  lo[1, k], hi[1, k], tol):
                    f |= 2
            disc = al**2 - 2 * j * om
            if disc >= 0:
                sq = np.sqrt(disc)
                for sign in (1.0, -1.0):
                    if j != 0:
                        r = (-al + sign * sq) / j
                    elif al != 0:
                        r = -om / al
                    else:
                        r = -1.0
                    if r > 0 and r < h and _outside(
                            th + om * r + al * r**2 / 2 + j * r**3 / 6,
                            lo[0, k], hi[0, k], tol):
                        f |= 1
        flags[k] = f
    return flags


@_jit
def terminal_step(alpha, x_s, h, target, p_u, active, p_a, sweeps):
    """The compiled `_mpc_warm.terminal_step` (same arguments, p_a an array; same results)."""
    k_joints, n1 = alpha.shape
    n = n1 - 1
    b0, b1, b2 = h**3 / 6, h**2 / 2, h
    d = np.empty(n)
    g = np.empty((n, 3))
    for i in range(n):
        d[i] = (n - 1 - i) * h
        g[i, 0] = b0 + d[i] * b1 + d[i] ** 2 / 2 * b2
        g[i, 1] = b1 + d[i] * b2
        g[i, 2] = b2
    any_pa = False
    for k in range(k_joints):
        if p_a[k] > 0:
            any_pa = True
    loops = max(1, sweeps) if any_pa else 1
    states = np.empty((k_joints, n1, 3))
    jerks = np.empty((k_joints, n))
    lam = np.empty((k_joints, n, 3))
    nu_out = np.zeros((k_joints, 2))
    pinned = np.empty((k_joints, 3))
    ones = np.full(n, h)
    du = np.empty(n)
    suffix = np.empty(n)
    new_alpha = np.empty(n1)
    for k in range(k_joints):
        _integrate_into(states, k, x_s[k, 0], x_s[k, 1], alpha[k], ones)
        r0 = target[k, 0] - states[k, n, 0]
        r1 = target[k, 1] - states[k, n, 1]
        g00 = 0.0
        g01 = 0.0
        g11 = 0.0
        for i in range(n):
            if not active[k, i]:
                g00 += g[i, 0] * g[i, 0]
                g01 += g[i, 0] * g[i, 1]
                g11 += g[i, 1] * g[i, 1]
        g00 /= p_u[k]
        g01 /= p_u[k]
        g11 /= p_u[k]
        det = g00 * g11 - g01 * g01
        half_tr = (g00 + g11) / 2
        root = np.sqrt(((g00 - g11) / 2) ** 2 + g01**2)
        ok = half_tr - root > 0 and (half_tr + root) / (half_tr - root) < 1e12
        i00, i01, i11 = (g11 / det, -g01 / det, g00 / det) if ok else (0.0, 0.0, 0.0)
        nu0 = 0.0
        nu1 = 0.0
        for i in range(n):
            suffix[i] = 0.0
        for _ in range(loops):
            e0 = 0.0
            e1 = 0.0
            for i in range(n):
                ex = -h * p_a[k] * suffix[i] / p_u[k] * (0.0 if active[k, i] else 1.0)
                du[i] = ex
                e0 += ex * g[i, 0]
                e1 += ex * g[i, 1]
            q0 = r0 - e0
            q1 = r1 - e1
            nu0 = -(i00 * q0 + i01 * q1)
            nu1 = -(i01 * q0 + i11 * q1)
            acc = 0.0
            for i in range(n):
                if not active[k, i]:
                    du[i] += -(g[i, 0] * nu0 + g[i, 1] * nu1) / p_u[k]
                acc += du[i] * h
                suffix[i] = acc                  # δθ̈ at knot i + 1 for now
            acc = 0.0
            for i in range(n - 1, -1, -1):
                acc += suffix[i]
                suffix[i] = acc                  # Σ_{j ≥ i} δθ̈_{j+1}
        acc = 0.0
        new_alpha[0] = alpha[k, 0]
        for i in range(n):
            jerks[k, i] = (alpha[k, i + 1] - alpha[k, i]) / h + du[i]
            acc += jerks[k, i] * h
            new_alpha[i + 1] = alpha[k, 0] + acc
        _integrate_into(states, k, x_s[k, 0], x_s[k, 1], new_alpha, ones)
        for i in range(n):
            lam[k, i, 0] = -nu0
            lam[k, i, 1] = -(d[i] * nu0 + nu1)
            lam[k, i, 2] = -(d[i] ** 2 / 2 * nu0 + d[i] * nu1) - p_a[k] * suffix[i]
        nu_out[k, 0] = nu0
        nu_out[k, 1] = nu1
        pinned[k, 0] = lam[k, 0, 0]
        pinned[k, 1] = h * lam[k, 0, 0] + lam[k, 0, 1]
        pinned[k, 2] = h**2 / 2 * lam[k, 0, 0] + h * lam[k, 0, 1] + lam[k, 0, 2]
    return states, jerks, lam, nu_out, pinned


@_jit
def _on_segment(segments, k, seg, d):
    """(θ, θ̇, θ̈) of spline k at d into segment seg (segments as `sample`)."""
    th = segments[k, seg, 0]
    om = segments[k, seg, 1]
    al = segments[k, seg, 2]
    j = segments[k, seg, 3]
    return th + om * d + al * d**2 / 2 + j * d**3 / 6, om + al * d + j * d**2 / 2, al + j * d


@_jit
def sample(times, segments, s):
    """(3, K, m) (θ, θ̇, θ̈) of jerk splines at the shared times s (m,), as
    `mpc.JerkSpline.sample`: times (n + 1,) knots; segments (K, n, 4) (θ, θ̇, θ̈, jerk) at
    each segment's start; s clipped to [0, duration], right-continuous at the knots."""
    n = times.shape[0] - 1
    k_joints = segments.shape[0]
    m = s.shape[0]
    out = np.empty((3, k_joints, m))
    duration = times[n]
    seg = 0
    for q in range(m):
        x = min(max(s[q], 0.0), duration)
        # the segment of np.searchsorted(times, x, "right") − 1 clipped to [0, n − 1]:
        # walked on from the previous sample's (ascending s), searched if x lies before it
        while seg < n - 1 and x >= times[seg + 1]:
            seg += 1
        if seg > 0 and x < times[seg]:
            seg = min(max(np.searchsorted(times, x, side="right") - 1, 0), n - 1)
        d = x - times[seg]
        for k in range(k_joints):
            out[0, k, q], out[1, k, q], out[2, k, q] = _on_segment(segments, k, seg, d)
    return out


@_jit
def swing_torques(times, segments, s, p):
    """(m, 2) joint torques τ = M(φ) φ̈ + C(φ, φ̇) φ̇ + g(φ) [N m] along two-joint jerk splines
    (times, segments as `sample`) at the times s (m,): the closed form of
    `wambat.model.arm.planar.inverse_dynamics`, same operations, with p = (l1, m1, r1, beta1,
    inertia1, m2, r2, beta2, inertia2, gravity) of the `PlanarModel`."""
    l1, m1, r1, beta1, inertia1, m2, r2, beta2, inertia2, gravity = (
        p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9])
    x = sample(times, segments, s)
    m = s.shape[0]
    out = np.empty((m, 2))
    m22 = inertia2 + m2 * r2**2
    for q in range(m):
        f1, f2 = x[0, 0, q], x[0, 1, q]
        w1, w2 = x[1, 0, q], x[1, 1, q]
        a1, a2 = x[2, 0, q], x[2, 1, q]
        rel = f2 + beta2
        abs2 = f1 + f2 + beta2
        c = np.cos(rel)
        m12 = m22 + m2 * l1 * r2 * c
        m11 = inertia1 + m1 * r1**2 + m22 + m2 * l1**2 + 2.0 * m2 * l1 * r2 * c
        h = m2 * l1 * r2 * np.sin(rel)
        g2 = gravity * m2 * r2 * np.cos(abs2)
        g1 = gravity * (m1 * r1 * np.cos(f1 + beta1) + m2 * l1 * np.cos(f1)) + g2
        out[q, 0] = (m11 * a1 + m12 * a2) + -h * (2.0 * w1 * w2 + w2**2) + g1
        out[q, 1] = (m12 * a1 + m22 * a2) + h * w1**2 + g2
    return out


@_jit
def torque_sample_times(duration, step):
    """(m,) sample times of the exact torque check: np.arange(0, duration, step) (the same
    count, ⌈duration / step⌉, and values i · step) and then duration itself."""
    n = int(np.ceil(duration / step))
    out = np.empty(n + 1)
    for i in range(n):
        out[i] = i * step
    out[n] = duration
    return out


@_jit
def torque_check(times, segments, duration, step, p, lo, hi):
    """`swing_torques` at `torque_sample_times(duration, step)` and the reduction of
    `torque.check_torque` in one pass: (the sample times s (m,), torques (m, 2), worst (2,)
    index of the largest excess max(τ − hi, lo − τ) per joint (the first; a NaN counts as
    largest, as np.argmax), its excess (2,), peak |τ| (2,) (NaN propagates))."""
    s = torque_sample_times(duration, step)
    tau = swing_torques(times, segments, s, p)
    m = s.shape[0]
    worst = np.zeros(2, dtype=np.int64)
    excess = np.empty(2)
    peak = np.empty(2)
    for k in range(2):
        best = -np.inf
        idx = 0
        found_nan = False
        top = 0.0
        top_nan = False
        for q in range(m):
            v = tau[q, k]
            a = v - hi[k]
            b = lo[k] - v
            if np.isnan(a) or np.isnan(b):
                e = np.nan
            else:
                e = a if a >= b else b
            if not found_nan:
                if np.isnan(e):
                    best, idx, found_nan = e, q, True
                elif e > best:
                    best, idx = e, q
            if np.isnan(v):
                top_nan = True
            elif abs(v) > top:
                top = abs(v)
        worst[k] = idx
        excess[k] = best
        peak[k] = np.nan if top_nan else top
    return s, tau, worst, excess, peak


@_jit
def warm_vectors(s, pinned, jerk0, states, jerks, lam, nu, dpin, active, h, y_solved,
                 row_scale, var_scale, p_diag, at_indptr, at_indices, at_data, box_coef,
                 box0):
    """(z (n_var,), y (n_con,)) for OSQP, as `_mpc_warm.warm_vectors`: knots ≤ s
    pinned (K, s+1, 3) and the jerks before s jerk0 (K,), then the step's states (K, n+1, 3)
    and jerks (K, n); the duals y_solved plus the step's costates lam (K, n, 3) on the
    dynamics rows, dpin (K, 3) on knot s, nu (K, 2) on the terminal rows, lam · B on the
    held (active) jerk rows; then each pinned variable's box-row dual set so that
    (P z + Aᵀ y)_v = 0 (Aᵀ as CSR: at_indptr, at_indices, at_data; P diagonal p_diag; the
    box row of variable v is box0 + v with coefficient box_coef[v])."""
    k_joints = pinned.shape[0]
    n = jerks.shape[1]
    m = s + n
    n1 = m + 1
    n_state = k_joints * n1 * 3
    n_var = var_scale.shape[0]
    z = np.empty(n_var)
    for j in range(k_joints):
        for i in range(n1):
            for c in range(3):
                v = (j * n1 + i) * 3 + c
                val = pinned[j, i, c] if i < s else states[j, i - s, c]
                z[v] = val / var_scale[v]
        for i in range(m):
            v = n_state + j * m + i
            z[v] = (jerk0[j] if i < s else jerks[j, i - s]) / var_scale[v]
    y = y_solved.copy()
    b0, b1, b2 = h**3 / 6, h**2 / 2, h
    for j in range(k_joints):
        for i in range(s, m):
            for c in range(3):
                r = (j * m + i) * 3 + c
                y[r] += lam[j, i - s, c] / row_scale[r]
            r = box0 + n_state + j * m + i
            if active[j, i - s]:
                y[r] += (lam[j, i - s, 0] * b0 + lam[j, i - s, 1] * b1
                         + lam[j, i - s, 2] * b2) / row_scale[r]
        for c in range(3):
            r = box0 + (j * n1 + s) * 3 + c
            y[r] += dpin[j, c] / row_scale[r]
        for c in range(2):
            r = box0 + (j * n1 + m) * 3 + c
            y[r] += nu[j, c] / row_scale[r]
    # residuals of the pinned variables first (each box row touches its variable only)
    n_pin = k_joints * ((s + 1) * 3 + s)
    vars_ = np.empty(n_pin, dtype=np.int64)
    q = 0
    for j in range(k_joints):
        for v in range(j * n1 * 3, j * n1 * 3 + (s + 1) * 3):
            vars_[q] = v
            q += 1
    for j in range(k_joints):
        for v in range(n_state + j * m, n_state + j * m + s):
            vars_[q] = v
            q += 1
    res = np.empty(n_pin)
    for q in range(n_pin):
        v = vars_[q]
        acc = p_diag[v] * z[v]
        for p in range(at_indptr[v], at_indptr[v + 1]):
            acc += at_data[p] * y[at_indices[p]]
        res[q] = acc
    for q in range(n_pin):
        v = vars_[q]
        y[box0 + v] -= res[q] / box_coef[v]
    return z, y


@_jit
def box_bounds(l_box, u_box, l0, u0, inv, lo, hi, angle_range, velocity_range, start, jerk,
               s, h0, spacing):
    """The box rows' scaled bounds of one cycle written into l_box, u_box (n_var,), as
    `_mpc_qp.SwingQP._box_bounds`: the templates l0, u0; the terminal (φ, ω) ranges (K, 2)
    at knot M clipped to lo, hi (K, 4) unless an equality; knots 0..s pinned to the lead-in
    cubic from start (K, 3) with jerk (K,) (knot i at (i − s) Δ + h0 after t_a), the jerks
    before s to jerk. Returns the pinned states (K, s+1, 3)."""
    k_joints = start.shape[0]
    n_var = l0.shape[0]
    m = (n_var // k_joints - 3) // 4           # n_var = K (3 (M+1) + M)
    n1 = m + 1
    n_state = k_joints * n1 * 3
    l_box[:] = l0
    u_box[:] = u0
    for j in range(k_joints):
        for comp in range(2):
            a = angle_range[j, 0] if comp == 0 else velocity_range[j, 0]
            b = angle_range[j, 1] if comp == 0 else velocity_range[j, 1]
            v = (j * n1 + m) * 3 + comp
            if a == b:
                l_box[v] = a * inv[v]
                u_box[v] = b * inv[v]
            else:
                l_box[v] = max(lo[j, comp], a) * inv[v]
                u_box[v] = min(hi[j, comp], b) * inv[v]
    pinned = np.empty((k_joints, s + 1, 3))
    for j in range(k_joints):
        th, om, al, jk = start[j, 0], start[j, 1], start[j, 2], jerk[j]
        for i in range(s + 1):
            t = (i - s) * spacing + h0
            pinned[j, i, 0] = th + om * t + al * t**2 / 2 + jk * t**3 / 6
            pinned[j, i, 1] = om + al * t + jk * t**2 / 2
            pinned[j, i, 2] = al + jk * t
            for c in range(3):
                v = (j * n1 + i) * 3 + c
                l_box[v] = pinned[j, i, c] * inv[v]
                u_box[v] = l_box[v]
        for i in range(s):
            v = n_state + j * m + i
            l_box[v] = jerk[j] * inv[v]
            u_box[v] = l_box[v]
    return pinned


@_jit
def clip_bounds(lower, upper, infinity, out_l, out_u):
    """out_l, out_u ← lower, upper clipped to [−infinity, infinity] (as np.maximum,
    np.minimum); whether no row has l > u (as not np.any(out_l > out_u): NaN passes)."""
    ok = True
    for r in range(lower.shape[0]):
        a = lower[r]
        b = upper[r]
        if a < -infinity:
            a = -infinity
        if b > infinity:
            b = infinity
        out_l[r] = a
        out_u[r] = b
        if a > b:
            ok = False
    return ok


@_jit
def open_pins(l_box, u_box, y_box, s, k_joints, m, band):
    """Widen each pinned box row (knots 0..s, jerks before s; l = u = v) to a band of width
    2 band on the side away from which its dual y_box pushes: [v − 2 band, v] for y > 0
    (the upper bound active), [v, v + 2 band] otherwise. A point that is optimal with the
    rows pinned, with these duals, stays optimal, and OSQP keeps the rows' class
    (inequality) from cycle to cycle (`_mpc_qp.PIN_BAND`)."""
    n1 = m + 1
    n_state = k_joints * n1 * 3
    for j in range(k_joints):
        for v in range(j * n1 * 3, j * n1 * 3 + (s + 1) * 3):
            if y_box[v] > 0:
                l_box[v] -= 2 * band
            else:
                u_box[v] += 2 * band
        for v in range(n_state + j * m, n_state + j * m + s):
            if y_box[v] > 0:
                l_box[v] -= 2 * band
            else:
                u_box[v] += 2 * band


@_jit
def state_at(times, segments, x):
    """(K, 4) (θ, θ̇, θ̈) of jerk splines at one time x and the jerk of its segment, as
    `mpc.JerkSpline.sample` and `jerk` (times, segments as `sample`; x clipped to [0,
    duration], right-continuous at the knots)."""
    n = times.shape[0] - 1
    k_joints = segments.shape[0]
    out = np.empty((k_joints, 4))
    x = min(max(x, 0.0), times[n])
    seg = min(max(np.searchsorted(times, x, side="right") - 1, 0), n - 1)
    d = x - times[seg]
    for k in range(k_joints):
        out[k, 0], out[k, 1], out[k, 2] = _on_segment(segments, k, seg, d)
        out[k, 3] = segments[k, seg, 3]
    return out


@_jit
def moved_start(guess, s, pinned, jerk0, target, jerk_lo, jerk_hi, active_dual, p_u, p_a,
                h, y_solved, row_scale, var_scale, p_diag, at_indptr, at_indices, at_data,
                box_coef, box0):
    """(z, y) for OSQP as `_mpc_warm.moved_start` in one pass: θ̈ of the guess (K, M+1, 3)
    after knot s (the pinned θ̈ at s), the held jerks (within 1e-3 of the range jerk_lo,
    jerk_hi (K,) from a bound, or whose box row's dual in y_solved exceeds active_dual),
    `terminal_step` onto target (K, 2) (3 sweeps), then `warm_vectors` (the other arguments
    as there)."""
    k_joints = guess.shape[0]
    m = guess.shape[1] - 1
    n = m - s
    n_state = k_joints * (m + 1) * 3
    alpha = np.empty((k_joints, n + 1))
    x_s = np.empty((k_joints, 3))
    active = np.empty((k_joints, n), dtype=np.bool_)
    for j in range(k_joints):
        alpha[j, 0] = pinned[j, s, 2]
        for i in range(1, n + 1):
            alpha[j, i] = guess[j, s + i, 2]
        for c in range(3):
            x_s[j, c] = pinned[j, s, c]
        band = 1e-3 * (jerk_hi[j] - jerk_lo[j])
        for i in range(n):
            jerk = (alpha[j, i + 1] - alpha[j, i]) / h
            active[j, i] = (jerk >= jerk_hi[j] - band or jerk <= jerk_lo[j] + band
                            or abs(y_solved[box0 + n_state + j * m + s + i]) > active_dual)
    states, jerks, lam, nu, dpin = terminal_step(alpha, x_s, h, target, p_u, active, p_a, 3)
    return warm_vectors(s, pinned, jerk0, states, jerks, lam, nu, dpin, active, h, y_solved,
                        row_scale, var_scale, p_diag, at_indptr, at_indices, at_data,
                        box_coef, box0)


@_jit
def rebuild_checked(start, alpha_s, jerks, spacing, h0, target, lo, hi, tol):
    """`rebuild` and `violations` in one call, with the spline's arrays: (knots (K, N, 3),
    times (N,) from t_a (the cumulative segment lengths, as np.cumsum), segments (K, N − 1,
    4) (θ, θ̇, θ̈ at each segment's start and its jerk Δθ̈ / Δt, as `JerkSpline._segments`),
    `Violation` flags (K,))."""
    knots = rebuild(start, alpha_s, jerks, spacing, h0, target)
    k_joints, n_knots, _ = knots.shape
    lengths = np.full(n_knots - 1, spacing)
    if h0 > 0:
        lengths[0] = h0
    times = np.empty(n_knots)
    times[0] = 0.0
    for i in range(n_knots - 1):
        times[i + 1] = times[i] + lengths[i]
    segments = np.empty((k_joints, n_knots - 1, 4))
    for k in range(k_joints):
        for i in range(n_knots - 1):
            for c in range(3):
                segments[k, i, c] = knots[k, i, c]
            segments[k, i, 3] = (knots[k, i + 1, 2] - knots[k, i, 2]) / (times[i + 1] - times[i])
    return knots, times, segments, violations(knots, lengths, lo, hi, tol)


@_jit
def sample_knots(times, segments, m, n, h0, spacing, shift):
    """(3, K, m + 1) `sample` at the knots of a QP of m intervals whose last n follow the
    lead-in h0 (`SwingQP.knot_offsets`: knot i at (i − (m − n)) Δ + h0 after t_a), moved
    by shift and clipped at 0 (`ArmMpc._guess`: the previous plan at the new knots)."""
    at = np.empty(m + 1)
    for i in range(m + 1):
        at[i] = max((i - (m - n)) * spacing + h0 + shift, 0.0)
    return sample(times, segments, at)


@_jit
def state_and_deviation(times, segments, x, start):
    """(`state_at(times, segments, x)` (K, 4), the largest |θ, θ̇, θ̈ there − start (K, 3)|,
    NaN if any is NaN, as np.max(np.abs(...))): whether a start lies on the splines."""
    out = state_at(times, segments, x)
    dev = 0.0
    for k in range(out.shape[0]):
        for c in range(3):
            d = abs(out[k, c] - start[k, c])
            if np.isnan(d):
                return out, np.nan
            if d > dev:
                dev = d
    return out, dev


@_jit
def unpack_solution(x, var_scale, pinned, s, k_joints, m):
    """(knots (K, M − s + 1, 3), jerks (K, M − s)) of knots s..M in physical units from
    OSQP's scaled solution x (n_var,), as `_mpc_qp.SwingQP._result`: x · var_scale, knot s
    set to the pinned state (K, s + 1, 3)[:, s]."""
    n1 = m + 1
    n_state = k_joints * n1 * 3
    knots = np.empty((k_joints, m - s + 1, 3))
    jerks = np.empty((k_joints, m - s))
    for j in range(k_joints):
        for c in range(3):
            knots[j, 0, c] = pinned[j, s, c]
        for i in range(s + 1, n1):
            for c in range(3):
                v = (j * n1 + i) * 3 + c
                knots[j, i - s, c] = x[v] * var_scale[v]
        for i in range(s, m):
            v = n_state + j * m + i
            jerks[j, i - s] = x[v] * var_scale[v]
    return knots, jerks
