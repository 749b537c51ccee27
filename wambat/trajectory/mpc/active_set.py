"""The swing QP's exact optimum by a structured active-set solve: OSQP's warm start.

An ADMM re-solve is slow exactly where the previous cycle's active set no longer holds
(a terminal state that moves by σ = 0.01 rad / 0.05 rad/s per frame makes J1's jerk and
acceleration bounds come and go: 25–30 OSQP iterations). From the exact optimum, primal and
dual, OSQP stops after its first iteration. Without the torque rows the swing QP of
`_mpc_qp` separates by joint, and per joint it is small and banded in θ̈ at the knots:

    min  Σ_i ½ p_u ((a_{i+1} − a_i) / Δ)² + Σ_k ½ p_a a_k²      (a_k = θ̈ at knot s + k)
    s.t. θ(t*) = φ, θ̇(t*) = ω  (linear in a: the exact constant-jerk integration),
         a_lo ≤ a_k ≤ a_hi,  j_lo Δ ≤ a_{i+1} − a_i ≤ j_hi Δ,   a_0 pinned (the lead-in).

A working set (knots held at an acceleration bound, intervals held at a jerk bound) turns
the knots into groups: knots joined by held intervals move together (offset by the held
jerks); a group with the pinned knot or a held knot is fixed. The equality-constrained
problem in the free groups' values has a tridiagonal Hessian (one jerk term between
neighbouring groups) and the two terminal rows: three tridiagonal solves and a 2 × 2 one.
The working set is updated as a primal-dual active-set method does (add the violated
bounds, drop the held ones whose multiplier has the wrong sign) until it no longer changes.

The multipliers come from stationarity knot by knot (swept along each group), then the
costates of the dynamics rows backwards from t* (λ_{M−1} = −(P x_M + μ_M), λ_{k−1} =
Aᵀ λ_k − P x_k − μ_k). The θ and θ̇ boxes and the torque rows are left out of the solve:
when the solution meets them too it is the optimum of the whole QP (the optimum of a
relaxation that is feasible); when it does not, or the solve fails, the caller falls back
to the step of `_mpc_warm`. Compiled with numba when it imports (`_mpc_jit._jit`); the
same loops run as plain Python otherwise. Checked against OSQP solved tightly and against
the QP's KKT conditions in `tests/trajectory/mpc/test_active_set.py`.
"""

from __future__ import annotations

import numpy as np

from wambat.trajectory.mpc.kernels import _jit

__all__ = ["EXACT", "MAX_PASSES", "NOT_CONVERGED", "NOT_EQUALITY", "OUTCOMES", "SINGULAR",
           "STATE_BOX", "TORQUE_ROWS", "exact_start", "joint_optimum", "torque_rows_hold"]

# active-set passes per joint before giving up (a warm cycle needs 1–4)
MAX_PASSES = 30

# outcome codes of `joint_optimum` / `exact_start` (compiled code returns integers)
EXACT = 0              # the optimum of the joint's QP, θ and θ̇ boxes met
NOT_CONVERGED = 1      # the working set still changed after MAX_PASSES
SINGULAR = 2           # the free groups cannot move the terminal state (fewer than two)
STATE_BOX = 3          # the optimum leaves a θ or θ̇ box (not in the solve)
NOT_EQUALITY = 4       # the terminal rows are ranges, not an equality
TORQUE_ROWS = 5        # the optimum leaves a torque row (not in the solve)
OUTCOMES = {EXACT: "exact", NOT_CONVERGED: "not_converged", SINGULAR: "singular",
            STATE_BOX: "state_box", NOT_EQUALITY: "not_equality", TORQUE_ROWS: "torque_rows"}


@_jit
def _terminal_weights(n, h):
    """(w0, w1) (n + 1,) each: θ(t*) − θ_s − n Δ θ̇_s = Σ w0_k a_k and θ̇(t*) − θ̇_s =
    Σ w1_k a_k for θ̈ a_k at the knots, linear between them (the exact integration)."""
    w0 = np.empty(n + 1)
    w1 = np.empty(n + 1)
    for k in range(n + 1):
        w0[k] = h * h * (n - k)
        w1[k] = h
    w0[0] = h * h * (1.0 / 3.0 + (n - 1) / 2.0)
    w0[n] = h * h / 6.0
    w1[0] = h / 2.0
    w1[n] = h / 2.0
    return w0, w1


@_jit
def _tridiagonal_solve(diag, sub, rhs):
    """x with T x = rhs (columns of rhs (F, R)), T symmetric tridiagonal: diag (F,), sub
    (F,) (sub[f] couples f − 1 and f; sub[0] unused), positive definite (Thomas)."""
    f_n, r_n = rhs.shape
    c = np.empty(f_n)
    x = rhs.copy()
    denom = diag[0]
    for r in range(r_n):
        x[0, r] /= denom
    for f in range(1, f_n):
        c[f - 1] = sub[f] / denom
        denom = diag[f] - sub[f] * c[f - 1]
        for r in range(r_n):
            x[f, r] = (x[f, r] - sub[f] * x[f - 1, r]) / denom
    for f in range(f_n - 2, -1, -1):
        for r in range(r_n):
            x[f, r] -= c[f] * x[f + 1, r]
    return x


@_jit
def joint_optimum(a0, th0, om0, phi, omega, n, h, a_lo, a_hi, j_lo, j_hi, th_lo, th_hi,
                  om_lo, om_hi, p_u, p_a, acc, jerk):
    """The optimum of one joint's swing QP over n intervals of Δ = h [s] from the pinned
    knot (θ_s, θ̇_s, θ̈_s) = (th0, om0, a0) to (φ, ω) at t*.

    a_lo, a_hi: θ̈ range [rad/s²]; j_lo, j_hi: jerk range [rad/s³]; th_lo .. om_hi: the θ, θ̇
    boxes checked afterwards at the knots before t*; p_u, p_a: the cost's curvature in the
    jerk and θ̈ (½ p_u u² per interval, ½ p_a θ̈² per knot). acc (n + 1,) and jerk (n,)
    int8: the initial working set (+1 held at the upper bound, −1 at the lower, 0 free;
    acc[0] unused), updated in place. Returns (code, a (n + 1,) θ̈ at the knots, ma (n + 1,)
    multipliers of the θ̈ bounds (ma[0]: the pinned knot's, 0), mj (n,) of the jerk bounds
    on a_{i+1} − a_i, nu (2,) of the terminal rows θ(t*) = φ, θ̇(t*) = ω), all in the
    Lagrangian cost + Σ μ · (row) (≥ 0 at an upper bound, ≤ 0 at a lower one).
    """
    w0, w1 = _terminal_weights(n, h)
    c = p_u / (h * h)
    a = np.zeros(n + 1)
    ma = np.zeros(n + 1)
    mj = np.zeros(n)
    nu = np.zeros(2)
    gid = np.empty(n + 1, dtype=np.int64)
    off = np.empty(n + 1)
    scale = p_u / h * (j_hi - j_lo) + p_a * (a_hi - a_lo) + 1e-300
    tol_m = 1e-10 * scale                    # multiplier sign test
    tol_a = 1e-9 * (a_hi - a_lo)             # bound tests
    tol_j = 1e-9 * (j_hi - j_lo)
    for _ in range(MAX_PASSES):
        # groups: knots joined by held intervals, offsets by the held jerks
        g = 0
        gid[0] = 0
        off[0] = 0.0
        for k in range(1, n + 1):
            if jerk[k - 1] != 0:
                gid[k] = g
                off[k] = off[k - 1] + (j_hi if jerk[k - 1] > 0 else j_lo) * h
            else:
                g += 1
                gid[k] = g
                off[k] = 0.0
        n_groups = g + 1
        fixed = np.zeros(n_groups, dtype=np.bool_)
        value = np.zeros(n_groups)
        fixed[0] = True
        value[0] = a0
        conflict = False
        for k in range(1, n + 1):
            if acc[k] != 0:
                v = (a_hi if acc[k] > 0 else a_lo) - off[k]
                gg = gid[k]
                if fixed[gg]:
                    if abs(value[gg] - v) > tol_a:   # fixed differently: free the interval
                        jerk[k - 1] = 0               # before (all such at once)
                        conflict = True
                    continue      # the same value (the pinned knot's kept exactly)
                fixed[gg] = True
                value[gg] = v
        if conflict:
            continue
        fidx = np.full(n_groups, -1, dtype=np.int64)
        n_free = 0
        for gg in range(n_groups):
            if not fixed[gg]:
                fidx[gg] = n_free
                n_free += 1
        if n_free < 2:
            return SINGULAR, a, ma, mj, nu
        diag = np.zeros(n_free)
        sub = np.zeros(n_free)
        rhs = np.zeros((n_free, 3))     # columns: linear term, terminal θ row, θ̇ row
        d0 = phi - th0 - n * h * om0
        d1 = omega - om0
        for k in range(n + 1):
            gg = gid[k]
            f = fidx[gg]
            if f < 0:
                known = value[gg] + off[k]
                d0 -= w0[k] * known
                d1 -= w1[k] * known
            else:
                rhs[f, 1] += w0[k]
                rhs[f, 2] += w1[k]
                d0 -= w0[k] * off[k]
                d1 -= w1[k] * off[k]
                if k >= 1:
                    diag[f] += p_a
                    rhs[f, 0] += p_a * off[k]
        for i in range(n):
            if jerk[i] != 0:
                continue
            f1, f2 = fidx[gid[i]], fidx[gid[i + 1]]
            delta = off[i + 1] - off[i]
            if f1 >= 0 and f2 >= 0:
                diag[f1] += c
                diag[f2] += c
                sub[f2] = -c
                rhs[f2, 0] += c * delta
                rhs[f1, 0] -= c * delta
            elif f2 >= 0:
                x1 = value[gid[i]] + off[i]
                diag[f2] += c
                rhs[f2, 0] += c * (off[i + 1] - x1)
            elif f1 >= 0:
                x2 = value[gid[i + 1]] + off[i + 1]
                diag[f1] += c
                rhs[f1, 0] -= c * (x2 - off[i])
        x = _tridiagonal_solve(diag, sub, rhs)
        s00 = s01 = s11 = t0 = t1 = 0.0
        for f in range(n_free):
            s00 += rhs[f, 1] * x[f, 1]
            s01 += rhs[f, 1] * x[f, 2]
            s11 += rhs[f, 2] * x[f, 2]
            t0 += rhs[f, 1] * x[f, 0]
            t1 += rhs[f, 2] * x[f, 0]
        det = s00 * s11 - s01 * s01
        if not det > 1e-12 * s00 * s11:
            return SINGULAR, a, ma, mj, nu
        t0 += d0
        t1 += d1
        nu[0] = -(s11 * t0 - s01 * t1) / det
        nu[1] = -(s00 * t1 - s01 * t0) / det
        for k in range(n + 1):
            gg = gid[k]
            f = fidx[gg]
            if f < 0:
                a[k] = value[gg] + off[k]
            else:
                a[k] = -(x[f, 0] + nu[0] * x[f, 1] + nu[1] * x[f, 2]) + off[k]
        _multipliers(a, n, h, p_u, p_a, w0, w1, nu, gid, acc, jerk, ma, mj)
        changed = False
        for k in range(1, n + 1):
            if acc[k] > 0 and ma[k] < -tol_m or acc[k] < 0 and ma[k] > tol_m:
                acc[k] = 0
                changed = True
            elif acc[k] == 0 and a[k] > a_hi + tol_a:
                acc[k] = 1
                changed = True
            elif acc[k] == 0 and a[k] < a_lo - tol_a:
                acc[k] = -1
                changed = True
        for i in range(n):
            u = (a[i + 1] - a[i]) / h
            if jerk[i] > 0 and mj[i] < -tol_m or jerk[i] < 0 and mj[i] > tol_m:
                jerk[i] = 0
                changed = True
            elif jerk[i] == 0 and u > j_hi + tol_j:
                jerk[i] = 1
                changed = True
            elif jerk[i] == 0 and u < j_lo - tol_j:
                jerk[i] = -1
                changed = True
        if changed:
            continue
        # the θ and θ̇ boxes at the knots before t* (not part of the solve)
        th, om = th0, om0
        for k in range(n - 1):
            th += h * om + h * h * (a[k] / 3.0 + a[k + 1] / 6.0)
            om += h * (a[k] + a[k + 1]) / 2.0
            if not (th_lo <= th <= th_hi and om_lo <= om <= om_hi):
                return STATE_BOX, a, ma, mj, nu
        return EXACT, a, ma, mj, nu
    return NOT_CONVERGED, a, ma, mj, nu


@_jit
def _multipliers(a, n, h, p_u, p_a, w0, w1, nu, gid, acc, jerk, ma, mj):
    """ma, mj from stationarity at every knot k ≥ 1, r_k + ma_k + mj_{k−1} − mj_k = 0
    (r_k: the gradient of cost + νᵀ(terminal rows) in a_k), group by group: a free group's
    held intervals by a forward sweep; a fixed group's up to its first fixing knot forward,
    after its last backwards; between two fixing knots the held intervals' multipliers are
    mj = c + Σ r, one free constant c, chosen nearest 0 among the values that give every
    held interval and the fixing knots the signs of their bounds (`_segment_constant`);
    each fixing knot's ma (the pinned knot's: none) is the remainder."""
    r = np.zeros(n + 1)
    for k in range(1, n + 1):
        grad = p_a * a[k] + p_u / h * (a[k] - a[k - 1]) / h
        if k < n:
            grad -= p_u / h * (a[k + 1] - a[k]) / h
        r[k] = grad + nu[0] * w0[k] + nu[1] * w1[k]
    ma[:] = 0.0
    mj[:] = 0.0
    first = 0
    while first <= n:
        last = first
        while last < n and gid[last + 1] == gid[first]:
            last += 1
        fix_lo, fix_hi = -1, -1
        for k in range(first, last + 1):
            if k == 0 or acc[k] != 0:
                if fix_lo < 0:
                    fix_lo = k
                fix_hi = k
        if fix_lo < 0:           # free group: forward sweep (the last knot's balance holds)
            for k in range(first, last):
                mj[k] = r[k] + (mj[k - 1] if k > first else 0.0)
        else:
            for k in range(first, fix_lo):              # up to the first fixing knot
                mj[k] = r[k] + (mj[k - 1] if k > first else 0.0)
            for k in range(last, fix_hi, -1):           # after the last one, backwards
                mj[k - 1] = (mj[k] if k < last else 0.0) - r[k]
            f = fix_lo
            while f < fix_hi:                           # segments between fixing knots
                g = f + 1
                while acc[g] == 0:
                    g += 1
                inflow = mj[f - 1] if f > first else 0.0
                outflow = (mj[g] if g < last else 0.0) if g == fix_hi else np.nan
                c = _segment_constant(r, jerk, acc, f, g, inflow, outflow)
                total = 0.0
                for k in range(f, g):
                    if k > f:
                        total += r[k]
                    mj[k] = c + total
                f = g
            for k in range(max(fix_lo, 1), fix_hi + 1):  # each fixing knot: the remainder
                if acc[k] != 0:
                    inflow = mj[k - 1] if k > first else 0.0
                    outflow = mj[k] if k < last else 0.0
                    ma[k] = -(r[k] + inflow - outflow)
        first = last + 1


@_jit
def _segment_constant(r, jerk, acc, f, g, inflow, outflow):
    """c of the held intervals f..g − 1 between the fixing knots f < g (mj_k = c + Σ_{f<i≤k}
    r_i): the value nearest 0 in [lo, hi], the range where each held interval's multiplier
    has its bound's sign (≥ 0 at an upper jerk bound) and so do ma_f = c − (r_f + inflow)
    (unless f is the pinned knot 0) and, when its outflow is known (not NaN), ma_g =
    outflow − (r_g + c + Σ_{f<i<g} r_i); 0 if that range is empty (the active-set update
    then drops a bound)."""
    lo, hi = -np.inf, np.inf
    total = 0.0
    for k in range(f, g):
        if k > f:
            total += r[k]
        if jerk[k] > 0:
            lo = max(lo, -total)
        elif jerk[k] < 0:
            hi = min(hi, -total)
    if f > 0:
        if acc[f] > 0:
            lo = max(lo, r[f] + inflow)
        else:
            hi = min(hi, r[f] + inflow)
    if not np.isnan(outflow):
        bound = outflow - r[g] - total
        if acc[g] > 0:
            hi = min(hi, bound)
        else:
            lo = max(lo, bound)
    if lo > hi:
        return 0.0
    return min(max(0.0, lo), hi)


@_jit
def exact_start(s, pinned, jerk0, target, box_lo, box_hi, p_u, p_a, h, y_solved, row_scale,
                var_scale, p_diag, at_indptr, at_indices, at_data, box_coef, box0,
                active_dual):
    """(code, z (n_var,), y (n_con,)) for OSQP of a `_mpc_qp.SwingQP` of K joints: every
    joint's `joint_optimum` from its pinned knot s (pinned (K, s+1, 3), jerk0 (K,) the
    jerk before s) to target (K, 2), the working set started from the box rows whose dual
    in y_solved exceeds active_dual (box_lo, box_hi (K, 4): the QP's θ, θ̇, θ̈, jerk
    ranges); z the states and jerks (pinned up to s), y the multipliers in OSQP's row units
    (y = ȳ / row_scale): the costates on the dynamics rows, the bounds' and terminal rows',
    and the pinned variables' box rows set so that stationarity P z + Aᵀ y = 0 holds on
    them (as `_mpc_jit.warm_vectors`). code: the worst joint's (EXACT = 0 for all)."""
    k_joints = pinned.shape[0]
    n_var = var_scale.shape[0]
    n_con = row_scale.shape[0]
    m = (n_var // k_joints - 3) // 4
    n1 = m + 1
    n = m - s
    n_state = k_joints * n1 * 3
    z = np.empty(n_var)
    ybar = np.zeros(n_con)
    code = EXACT
    for j in range(k_joints):
        acc = np.zeros(n + 1, dtype=np.int8)
        jerk = np.zeros(n, dtype=np.int8)
        for k in range(1, n + 1):
            dual = y_solved[box0 + (j * n1 + s + k) * 3 + 2]
            if abs(dual) > active_dual:
                acc[k] = 1 if dual > 0 else -1
        for i in range(n):
            dual = y_solved[box0 + n_state + j * m + s + i]
            if abs(dual) > active_dual:
                jerk[i] = 1 if dual > 0 else -1
        res, a, ma, mj, nu = joint_optimum(
            pinned[j, s, 2], pinned[j, s, 0], pinned[j, s, 1], target[j, 0], target[j, 1],
            n, h, box_lo[j, 2], box_hi[j, 2], box_lo[j, 3], box_hi[j, 3], box_lo[j, 0],
            box_hi[j, 0], box_lo[j, 1], box_hi[j, 1], p_u[j], p_a[j], acc, jerk)
        if res != EXACT:
            return res, z, ybar
        # primal: pinned knots and jerks, then the swing integrated exactly from knot s
        for i in range(s + 1):
            for cc in range(3):
                v = (j * n1 + i) * 3 + cc
                z[v] = pinned[j, i, cc] / var_scale[v]
        th, om = pinned[j, s, 0], pinned[j, s, 1]
        for k in range(1, n + 1):
            th += h * om + h * h * (a[k - 1] / 3.0 + a[k] / 6.0)
            om += h * (a[k - 1] + a[k]) / 2.0
            v = (j * n1 + s + k) * 3
            z[v] = th / var_scale[v]
            z[v + 1] = om / var_scale[v + 1]
            z[v + 2] = a[k] / var_scale[v + 2]
        for i in range(m):
            v = n_state + j * m + i
            u = jerk0[j] if i < s else (a[i - s + 1] - a[i - s]) / h
            z[v] = u / var_scale[v]
        # duals (physical): bounds, terminal rows, then the costates from t* backwards
        for k in range(1, n + 1):
            ybar[box0 + (j * n1 + s + k) * 3 + 2] = ma[k]
        for i in range(n):
            ybar[box0 + n_state + j * m + s + i] = h * mj[i]
        ybar[box0 + (j * n1 + m) * 3] = nu[0]
        ybar[box0 + (j * n1 + m) * 3 + 1] = nu[1]
        l0 = -nu[0]
        l1 = -nu[1]
        l2 = -(p_a[j] * a[n] + ma[n])
        for i in range(m - 1, s - 1, -1):       # λ_i of the dynamics row of interval i
            r = (j * m + i) * 3
            ybar[r] = l0
            ybar[r + 1] = l1
            ybar[r + 2] = l2
            if i > s:      # λ_{i−1} = Aᵀ λ_i − P x_i − μ_i at knot i (θ̈ only)
                k = i - s
                l2 = h * h / 2.0 * l0 + h * l1 + l2 - p_a[j] * a[k] - ma[k]
                l1 = h * l0 + l1
    y = np.empty(n_con)
    for r in range(n_con):
        y[r] = ybar[r] / row_scale[r]
    # the pinned variables' box rows: stationarity exactly (each row touches one variable)
    for j in range(k_joints):
        for v in range(j * n1 * 3, j * n1 * 3 + (s + 1) * 3):
            _settle(v, z, y, p_diag, at_indptr, at_indices, at_data, box_coef, box0)
        for v in range(n_state + j * m, n_state + j * m + s):
            _settle(v, z, y, p_diag, at_indptr, at_indices, at_data, box_coef, box0)
    return code, z, y


@_jit
def _settle(v, z, y, p_diag, at_indptr, at_indices, at_data, box_coef, box0):
    """y of variable v's box row set so that (P z + Aᵀ y)_v = 0."""
    acc = p_diag[v] * z[v]
    for p in range(at_indptr[v], at_indptr[v + 1]):
        acc += at_data[p] * y[at_indices[p]]
    y[box0 + v] -= acc / box_coef[v]


@_jit
def torque_rows_hold(z, var_scale, s, m, d_angle, d_velocity, d_acceleration, lo, hi):
    """Whether the linearized torque rows Σ_j,c ∂τ_q/∂x_{j,c} x_{j,c} ∈ [lo, hi] (M+1, 2)
    hold at the knots after s for the scaled variables z (2 joints)."""
    n1 = m + 1
    for i in range(s + 1, n1):
        for q in range(2):
            acc = 0.0
            for j in range(2):
                v = (j * n1 + i) * 3
                acc += (d_angle[i, q, j] * z[v] * var_scale[v]
                        + d_velocity[i, q, j] * z[v + 1] * var_scale[v + 1]
                        + d_acceleration[i, q, j] * z[v + 2] * var_scale[v + 2])
            if not lo[i, q] <= acc <= hi[i, q]:
                return False
    return True
