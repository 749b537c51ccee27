"""Planar impact under Coulomb friction in closed form (Section 2 of the paper).

`solve_batch` is the vectorized kernel the planner calls; `solve` validates one
impact, raises `InputError` for bad input and runs the same kernel, so the two
cannot disagree. Everything works in the contact frame (t, n) with t x n = 1,
t = (n_y, -n_x), and uses the scalars

    a = n^T W n,  b = t^T W n,  c = t^T W t,  v_n = n^T v,  v_t = t^T v.

Initial slip: I' = delta = n - s mu t with s = sign(v_t^-), eq. (12); v_t reaches 0
at I_ns, eq. (14); afterwards I' = sigma, eq. (16): stick (I_t' = -b/c) when
|b| <= mu c, else slip with I_t' = -mu sign(b) (reverse slip, or for v_t^- = 0
slip in the direction of b). The impulse is piecewise linear in I_n, eq. (17),
the energy E(I_n) piecewise quadratic, eqs. (18)-(20), (27), (29), (30). Every
root is taken in a cancellation-free form (see docs/impact.md).

Restitution hypotheses (registry `HYPOTHESES`): "stronge" (energetic, Section 2.2:
E drops to e^2 E_c at the end of compression and the impact ends at E = 0) and
"poisson" (kinetic, Section 2.6: I_nr = (1 + e) I_nc), which can create energy.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wambat.errors import InputError
from wambat.model.impact._ops import ArrayOps as _ArrayOps
from wambat.model.impact._ops import ScalarOps as _ScalarOps
from wambat.validate import (
    batch_size,
    finite,
    finite_array,
    in_closed,
    non_negative,
    real_array,
    spd,
    unit_vector,
)

__all__ = [
    "FINAL_MODES",
    "HYPOTHESES",
    "SEQUENCES",
    "ImpactBatch",
    "ImpactResult",
    "solve",
    "solve_batch",
]

SEQUENCES = ("c-r", "s-c-r", "c-s-r")  # event sequences of Section 2.5; batch code = index
FINAL_MODES = ("slip", "stick", "reverse")  # contact mode at the end; batch code = index
INVALID = -1  # sequence / final-mode code of a rejected batch row
UNIT_TOL = 1e-9  # allowed | |n| - 1 |, as wambat.validate.unit_vector
SYMMETRY_TOL = 1e-9  # allowed |W12 - W21| relative to max(1, max |W_ij|), as validate.spd


def _stronge(e, p1, p2, I_nc, I_ns, E_c, scr, csr, ops):
    """Stronge's hypothesis: (I_nr, dissipated by restitution, residual E) per row.

    After compression E = e^2 E_c - int_{I_nc}^{I_n} v_n dI_n (eq. 11); v_n grows
    linearly from 0 at I_nc with slope p1 (before s) or p2 (after s).
    """
    # s-c-r, eq. (29): E = e^2 E_c - p2 (I_n - I_nc)^2 / 2 = 0
    I_nr_scr = I_nc + e * ops.sqrt(2.0 * E_c / p2)
    # c-s-r, eq. (30): at I_ns, E_s = e^2 E_c - p1 d^2 / 2 with d = I_ns - I_nc,
    # v_n = p1 d; then E_s - v_ns y - p2 y^2 / 2 = 0 for y = I_n - I_ns >= 0
    d = I_ns - I_nc
    E_s = 0.5 * p1 * (e * I_nc - d) * (e * I_nc + d)
    v_ns = p1 * d
    den = v_ns + ops.sqrt(v_ns * v_ns + 2.0 * p2 * E_s)
    y = ops.where(den > 0.0, 2.0 * E_s / den, 0.0 * den)  # stable root of the quadratic
    I_nr = ops.where(scr, I_nr_scr, ops.where(csr, I_ns + y, (1.0 + e) * I_nc))  # c-r: eq. (24)
    return I_nr, (1.0 - e * e) * E_c, 0.0 * I_nr


def _poisson(e, p1, p2, I_nc, I_ns, E_c, scr, csr, ops):
    """Poisson's hypothesis, Section 2.6: I_nr = (1 + e) I_nc; work of v_n computed after."""
    I_nr = (1.0 + e) * I_nc
    return I_nr, None, None


HYPOTHESES: dict[str, Callable] = {"stronge": _stronge, "poisson": _poisson}


def _hypothesis(name: str) -> Callable:
    try:
        return HYPOTHESES[name]
    except (KeyError, TypeError):
        raise InputError(f"hypothesis = {name!r} must be one of {sorted(HYPOTHESES)}") from None


@dataclass(frozen=True)
class ImpactBatch:
    """Solved impacts over a batch shape S (invalid rows are NaN, codes -1).

    Impulses in N s, velocities in m/s, energies in J. Energies are those of the
    relative motion, 1/2 v^T W^-1 v, whose change equals the bodies' total.
    """

    valid: np.ndarray  # S bool: the row was a valid impact
    impulse: np.ndarray  # S+(2,) final impulse I_r on the object, eq. (17)
    v_after: np.ndarray  # S+(2,) post-impact contact velocity v^+ = v^- + W I_r
    sequence: np.ndarray  # S int8: index into SEQUENCES
    final_mode: np.ndarray  # S int8: index into FINAL_MODES
    I_nc: np.ndarray  # S normal impulse at the end of compression
    I_ns: np.ndarray  # S eq. (14): where slip delta brings v_t to 0 (inf: never; > I_nr: c-r)
    I_nr: np.ndarray  # S normal impulse at the end of restitution (total I_n)
    I_t: np.ndarray  # S tangential component t . I_r of the final impulse
    rate_initial: np.ndarray  # S dI_t/dI_n before s: t . delta = -mu sign(v_t^-), eq. (12)
    rate_after: np.ndarray  # S dI_t/dI_n after s: t . sigma, eq. (16)
    kinetic_before: np.ndarray  # S 1/2 v^-T W^-1 v^-
    kinetic_after: np.ndarray  # S 1/2 v^+T W^-1 v^+
    energy_compression: np.ndarray  # S E_c, energy stored at the end of compression
    dissipated_friction: np.ndarray  # S int mu |v_t| dI_n >= 0
    dissipated_restitution: np.ndarray  # S -int v_n dI_n; negative = energy created
    residual_energy: np.ndarray  # S E at the end: 0 (Stronge); E_r of Sect. 2.6 (Poisson)
    energy_created: np.ndarray  # S max(0, -dissipated_restitution)


@dataclass(frozen=True)
class ImpactResult:
    """One solved impact: the fields of `ImpactBatch` as scalars and names."""

    impulse: np.ndarray  # (2,) [N s]
    v_after: np.ndarray  # (2,) [m/s]
    sequence: str  # "c-r" | "s-c-r" | "c-s-r"
    final_mode: str  # "slip" | "stick" | "reverse"
    I_nc: float
    I_ns: float
    I_nr: float
    I_t: float
    rate_initial: float
    rate_after: float
    kinetic_before: float
    kinetic_after: float
    energy_compression: float
    dissipated_friction: float
    dissipated_restitution: float
    residual_energy: float
    energy_created: float
    hypothesis: str


def _kernel(W11, W12, W21, W22, nx, ny, vx, vy, mu, e, restitution, ops) -> dict:
    """The closed-form solution, elementwise over broadcast inputs; never raises.

    `ops` supplies where/sign/abs/sqrt/minimum/maximum for arrays or for scalars,
    so `solve` and `solve_batch` run the very same formulas.
    """
    tx, ty = ny, -nx  # t x n = 1
    Wnx, Wny = W11 * nx + W12 * ny, W21 * nx + W22 * ny
    Wtx, Wty = W11 * tx + W12 * ty, W21 * tx + W22 * ty
    a = nx * Wnx + ny * Wny  # n^T W n
    b = 0.5 * (tx * Wnx + ty * Wny + nx * Wtx + ny * Wty)  # t^T W n (symmetrized)
    c = tx * Wtx + ty * Wty  # t^T W t
    vn = nx * vx + ny * vy
    vt = tx * vx + ty * vy
    s = ops.sign(vt)
    smu = s * mu
    p1 = a - smu * b  # n^T W delta, eq. (12)
    q1 = b - smu * c  # t^T W delta
    I_ns = ops.where(vt * q1 < 0.0, -vt / q1, np.inf)  # eq. (14)
    I_ns = ops.where(vt == 0.0, 0.0 * vt, I_ns)
    stick = ops.abs(b) <= mu * c  # eq. (16), first form
    sig_t = ops.where(stick, -b / c, -mu * ops.sign(b))  # tangential part of sigma, eq. (16)
    p2 = a + b * sig_t  # n^T W sigma
    q2 = ops.where(stick, 0.0 * b, b + c * sig_t)  # t^T W sigma (0 while sticking)
    Inc_c = ops.where(p1 > 0.0, -vn / p1, np.inf)  # eq. (26)
    scr = I_ns <= Inc_c
    Ins_f = ops.where(scr, I_ns, 0.0 * vt)  # finite stand-in where s does not come first
    v_ns = vn + p1 * Ins_f  # v_n at s in s-c-r (<= 0)
    Inc = ops.where(scr, Ins_f - v_ns / p2, Inc_c)  # eq. (28) or (26)
    # E_c: trapezoids of -v_n, all terms >= 0 (eqs. 19, 20; c-r / c-s-r: v_n^2 / (2 p1))
    E_c = ops.where(scr, -0.5 * Ins_f * (vn + v_ns) + 0.5 * v_ns * v_ns / p2, -0.5 * vn * Inc)
    csr = ~scr & (I_ns <= (1.0 + e) * Inc)  # eq. (27): E_1(I_ns) >= 0 <=> I_ns <= (1+e) I_nc
    I_nr, D_r, E_r = restitution(e, p1, p2, Inc, I_ns, E_c, scr, csr, ops)
    L1 = ops.minimum(I_ns, I_nr)  # length of the first mode in I_n
    L2 = I_nr - L1
    I_t = -smu * L1 + sig_t * L2  # eq. (17)
    vn1, vt1 = vn + p1 * L1, vt + q1 * L1
    vn2, vt2 = vn1 + p2 * L2, vt1 + q2 * L2
    if D_r is None:  # Poisson: D_r = -int v_n dI_n by trapezoids, E_r = D_r (Sect. 2.6)
        D_r = -0.5 * (L1 * (vn + vn1) + L2 * (vn1 + vn2))
        E_r = D_r
    D_f = 0.5 * mu * (L1 * (ops.abs(vt) + s * vt1) + ops.abs(q2) * L2 * L2)  # int mu|v_t| dI_n
    det = a * c - b * b
    T0 = (a * vt * vt - 2.0 * b * vt * vn + c * vn * vn) / (2.0 * det)
    T1 = (a * vt2 * vt2 - 2.0 * b * vt2 * vn2 + c * vn2 * vn2) / (2.0 * det)
    reached = I_ns < I_nr
    return {
        "impulse": (I_nr * nx + I_t * tx, I_nr * ny + I_t * ty),
        "v_after": (vn2 * nx + vt2 * tx, vn2 * ny + vt2 * ty),
        "sequence": ops.where(scr, 1, ops.where(csr, 2, 0)),
        "final_mode": ops.where(~reached | (~stick & (s == 0.0)), 0, ops.where(stick, 1, 2)),
        "I_nc": Inc,
        "I_ns": I_ns,
        "I_nr": I_nr,
        "I_t": I_t,
        "rate_initial": -smu,
        "rate_after": sig_t,
        "kinetic_before": T0,
        "kinetic_after": T1,
        "energy_compression": E_c,
        "dissipated_friction": D_f,
        "dissipated_restitution": D_r,
        "residual_energy": E_r,
        "energy_created": ops.maximum(0.0 * D_r, -D_r),
        "_vn": vn,
        "_det": det,
        "_a": a,
    }


def _valid(W11, W12, W21, W22, nx, ny, vx, vy, mu, e, out, ops):
    """Rows that are a real impact with admissible parameters (the rules of `solve`).

    Non-finite input fails the comparisons (NaN) or the finiteness of the result.
    """
    scale = ops.maximum(ops.maximum(ops.abs(W11), ops.abs(W22)),
                        ops.maximum(ops.maximum(ops.abs(W12), ops.abs(W21)), 1.0))
    ok = ops.abs(W12 - W21) <= SYMMETRY_TOL * scale  # the rule of wambat.validate.spd
    ok = ok & (ops.abs(ops.sqrt(nx * nx + ny * ny) - 1.0) <= UNIT_TOL)
    # positive definite: det W > 0 from the entries (exact for an exactly singular W, where
    # the contact-frame ac - b^2 may round to a tiny positive number), and in the contact frame
    ok = ok & (W11 > 0.0) & (W11 * W22 - W12 * W21 > 0.0) & (out["_det"] > 0.0)
    ok = ok & (out["_a"] > 0.0) & (out["_vn"] < 0.0)
    ok = ok & (mu >= 0.0) & (mu < np.inf) & (e >= 0.0) & (e <= 1.0)
    for x in (out["I_nr"], *out["impulse"], *out["v_after"], out["kinetic_before"]):
        ok = ok & (ops.abs(x) < np.inf)
    return ok


def _solve_rows(args, restitution) -> tuple[dict, np.ndarray]:
    """Kernel + validity + masking on one block of rows (1-D or broadcastable arrays)."""
    with np.errstate(all="ignore"):
        # mypy reads a *-argument followed by positional ones as too many (a mypy limitation)
        out = _kernel(*args, restitution, _ArrayOps)  # type: ignore[call-arg]
        valid = _valid(*args, out, _ArrayOps)  # type: ignore[call-arg]
    shape, all_valid = valid.shape, bool(valid.all())  # the planner's usual case: no masking
    fields = {}
    for name in _FIELDS:
        x = out[name]
        if name in ("impulse", "v_after"):
            x, fill, mask = np.stack(np.broadcast_arrays(*x), axis=-1), np.nan, valid[..., None]
        else:
            fill, mask = (INVALID if name in _CODES else np.nan), valid
        x = np.asarray(x) if all_valid else np.where(mask, x, fill)
        if x.shape[:len(shape)] != shape:  # an input-independent field: give it the batch shape
            x = np.broadcast_to(x, shape + x.shape[len(shape):])
        fields[name] = x
    return fields, valid


_FIELDS = tuple(k for k in ImpactBatch.__dataclass_fields__ if k != "valid")
_CODES = ("sequence", "final_mode")
CHUNK = 8192  # rows per block: keeps the kernel's temporaries in cache (about 1.5x faster)


def solve_batch(W: ArrayLike, n: ArrayLike, v: ArrayLike, mu: ArrayLike, e: ArrayLike,
                hypothesis: str = "stronge") -> ImpactBatch:
    """Solve many impacts at once; bad rows give valid = False and NaN, never an exception.

    W: (..., 2, 2) inverse inertia [1/kg]; n: (..., 2) unit normal into the object;
    v: (..., 2) pre-impact contact velocity u_o - u_b [m/s], eq. (2); mu: (...)
    friction coefficient; e: (...) restitution coefficient; leading axes broadcast.
    Returns an `ImpactBatch` of arrays over the broadcast batch shape. Values that are not
    real numbers (strings, bools, complex), arrays of other trailing shapes, shapes that do
    not broadcast and batches over `wambat.validate.MAX_BATCH` raise `InputError`.
    """
    restitution = _hypothesis(hypothesis)
    W = real_array("W", W, shape=(2, 2))
    n = real_array("n", n, shape=(2,))
    v = real_array("v", v, shape=(2,))
    mu = real_array("mu", mu)
    e = real_array("e", e)
    try:
        shape = np.broadcast_shapes(W.shape[:-2], n.shape[:-1], v.shape[:-1], mu.shape,
                                    e.shape)
    except ValueError as err:
        raise InputError(f"the batch shapes of W {W.shape}, n {n.shape}, v {v.shape}, mu "
                         f"{mu.shape}, e {e.shape} do not broadcast") from err
    batch_size("the impact batch", math.prod(shape))
    cols = (W[..., 0, 0], W[..., 0, 1], W[..., 1, 0], W[..., 1, 1], n[..., 0], n[..., 1],
            v[..., 0], v[..., 1], mu, e)
    size = int(np.prod(shape))
    if size <= CHUNK:
        fields, valid = _solve_rows(cols, restitution)
        fields = {k: np.array(x, dtype=np.int8 if k in _CODES else float) for k, x in
                  fields.items()}  # own, writeable arrays
        return ImpactBatch(valid=valid, **fields)
    # flatten to rows (a column constant over the batch stays a scalar) and solve by blocks
    rows = [c if c.ndim == 0 else np.broadcast_to(c, shape).reshape(size) for c in cols]
    valid = np.empty(size, dtype=bool)
    fields = {k: np.empty((size, 2) if k in ("impulse", "v_after") else size,
                          dtype=np.int8 if k in _CODES else float) for k in _FIELDS}
    for lo in range(0, size, CHUNK):
        block = slice(lo, lo + CHUNK)
        part, valid[block] = _solve_rows([c if c.ndim == 0 else c[block] for c in rows],
                                         restitution)
        for k, x in part.items():
            fields[k][block] = x
    return ImpactBatch(valid=valid.reshape(shape),
                       **{k: x.reshape(shape + x.shape[1:]) for k, x in fields.items()})


def _check_one(W, n, v, mu, e) -> None:
    """Raise `InputError` naming the first bad value of one impact (slow path)."""
    W = spd("W", finite_array("W", W, shape=(2, 2)))
    n = unit_vector("n", finite_array("n", n, shape=(2,)), tol=UNIT_TOL)
    v = finite_array("v", v, shape=(2,))
    if W.ndim != 2 or n.ndim != 1 or v.ndim != 1:
        raise InputError(f"W, n, v have shapes {W.shape}, {n.shape}, {v.shape}, expected "
                         "(2, 2), (2,), (2,); use solve_batch for batches")
    non_negative("mu", mu)
    in_closed("e", e, 0.0, 1.0)
    vn = float(n[0] * v[0] + n[1] * v[1])  # as the kernel computes it
    if not vn < 0.0:
        raise InputError(f"v . n = {vn!r} must be < 0: no impact (the bodies do not approach "
                         f"along n = {n.tolist()}, v = {v.tolist()})")


def solve(W: ArrayLike, n: ArrayLike, v: ArrayLike, mu: float, e: float,
          hypothesis: str = "stronge") -> ImpactResult:
    """Solve one impact; raises `InputError` (a ValueError) naming a bad value.

    W: (2, 2) symmetric positive definite inverse inertia [1/kg], eq. (5) or (57);
    n: (2,) unit contact normal pointing into the object; v: (2,) pre-impact contact
    velocity u_o - u_b [m/s], eq. (2), with v . n < 0; mu >= 0; e in [0, 1].
    Runs the kernel of `solve_batch` on scalars (bitwise the same numbers).
    """
    restitution = _hypothesis(hypothesis)
    mu, e = finite("mu", mu), finite("e", e)       # real numbers: not "0.5", True, 1j
    Wa, na, va = real_array("W", W), real_array("n", n), real_array("v", v)
    ok_shape = Wa.shape == (2, 2) and na.shape == (2,) and va.shape == (2,)
    args = (*Wa.ravel(), *na, *va, np.float64(mu), np.float64(e)) if ok_shape else None
    if args is None:
        _check_one(W, n, v, mu, e)
        raise InputError(f"W, n, v = {W!r}, {n!r}, {v!r} must be a (2, 2) matrix and 2-vectors")
    with np.errstate(all="ignore"):
        out = _kernel(*args, restitution, _ScalarOps)  # type: ignore[call-arg]   # as above
        ok = _valid(*args, out, _ScalarOps)  # type: ignore[call-arg]
    if not ok:
        _check_one(Wa, na, va, mu, e)  # raises for every rule the input breaks
        det = Wa[0, 0] * Wa[1, 1] - Wa[0, 1] * Wa[1, 0]
        if not det > 0.0:  # singular W whose rounded eigenvalues passed validate.spd
            raise InputError(f"W = {Wa.tolist()} must be positive definite (det W = {det!r})")
        raise InputError(f"W = {Wa.tolist()}, n = {na.tolist()}, v = {va.tolist()}, mu = {mu!r}: "
                         "the closed form is not finite (W nearly singular or values too large)")
    impulse, v_after = np.array(out["impulse"]), np.array(out["v_after"])
    impulse.flags.writeable = v_after.flags.writeable = False
    scalars = {k: float(out[k]) for k in ImpactBatch.__dataclass_fields__
               if k not in ("valid", "impulse", "v_after", "sequence", "final_mode")}
    return ImpactResult(impulse=impulse, v_after=v_after, sequence=SEQUENCES[out["sequence"]],
                        final_mode=FINAL_MODES[out["final_mode"]], hypothesis=hypothesis,
                        **scalars)
