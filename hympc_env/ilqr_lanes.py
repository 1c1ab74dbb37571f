"""The step's iLQR laid out over problems: 4 problems per AVX2 instruction.

The scalar kernel (:func:`hympc_env.fast_mpc._solve_problem`) solves one problem at a time.
Here a block of 4 problems (one ``<4 x double>`` vector, :mod:`hympc_env.simd`) is solved
together: every per-problem array holds the 4 problems in its last, contiguous dimension
(``X[k, i, p]`` is state ``i`` at stage ``k`` of the problem in lane ``p``), and every
arithmetic statement of the scalar kernel becomes one vector statement on the 4 lanes.

**The same floats.** Each lane performs the scalar kernel's operations in the same order (the
statements are the scalar ones with vectors for scalars: no reassociation, no fused
multiply-add), and the parts that branch per problem run the scalar kernel's own functions on
the lane (the 4-input box QP, the Cholesky solve of the feedback gains). So a problem's
solution, cost, iteration count and convergence flag are bit for bit those of
:func:`hympc_env.fast_mpc.solve_problems`, whatever its lane, block or thread
(``tests/test_ilqr_lanes.py``).

**Masks.** Where the scalar kernel branches per problem (the backward pass's regularisation
retries and its failures, the forward line search, convergence), every lane keeps its own
flags; vector statements run on all lanes and commit only where the lane's mask says so
(:func:`hympc_env.simd.vselect`). A lane whose problem ends (converged, stopped, failed or at
``max_iter``) is written back and refilled with the next problem of its block's queue at the
next iteration, so lanes do not idle while the slowest problem of a block finishes.

Blocks run on numba threads (``prange``) and take the step's problems from one shared queue
(:func:`hympc_env.atomics.fetch_add`): a block whose thread another process holds off the
cores does not keep problems that a running block could solve. Which lane, block or thread
solves a problem does not change its floats.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numba import types

from hympc_env import fast_mpc
from hympc_env.atomics import fetch_add
from hympc_env.kernel_cache import compile_like
from hympc_env.simd import (
    WIDTH,
    mand,
    many,
    mnot,
    mor,
    msplat,
    mstore,
    vabs,
    vload,
    vmask,
    vmax,
    vmin,
    vselect,
    vsplat,
    vsqrt,
    vstore,
)  # fmt: skip

NX, NU = fast_mpc.NX, fast_mpc.NU
NZ = NX + NU
LW = WIDTH
"""Lanes (problems) per block."""


# --- vector access to [..., LW] arrays -------------------------------------------------------------
@nb.njit(inline="always")
def _g1(a, i):
    return vload(a, i * LW)


@nb.njit(inline="always")
def _s1(a, i, v):
    vstore(a, i * LW, v)


@nb.njit(inline="always")
def _g2(a, i, j):
    return vload(a, (i * a.shape[1] + j) * LW)


@nb.njit(inline="always")
def _s2(a, i, j, v):
    vstore(a, (i * a.shape[1] + j) * LW, v)


@nb.njit(inline="always")
def _g3(a, k, i, j):
    return vload(a, ((k * a.shape[1] + i) * a.shape[2] + j) * LW)


@nb.njit(inline="always")
def _s3(a, k, i, j, v):
    vstore(a, ((k * a.shape[1] + i) * a.shape[2] + j) * LW, v)


# --- the model on 4 lanes: fast_mpc's _deriv, _deriv_jac, _rk4, _rk4_jac_ws, _cost ----------------
@nb.njit(cache=True)
def _deriv4(z, u, a_ext, out):
    qw, qx, qy, qz = _g1(z, 6), _g1(z, 7), _g1(z, 8), _g1(z, 9)
    c, wx, wy, wz = _g1(u, 0), _g1(u, 1), _g1(u, 2), _g1(u, 3)
    _s1(out, 0, _g1(z, 3))
    _s1(out, 1, _g1(z, 4))
    _s1(out, 2, _g1(z, 5))
    _s1(out, 3, 2.0 * (qw * qy + qx * qz) * c + _g1(a_ext, 0))
    _s1(out, 4, 2.0 * (qy * qz - qw * qx) * c + _g1(a_ext, 1))
    _s1(out, 5, (qw * qw - qx * qx - qy * qy + qz * qz) * c + _g1(a_ext, 2))
    _s1(out, 6, 0.5 * (-wx * qx - wy * qy - wz * qz))
    _s1(out, 7, 0.5 * (wx * qw + wz * qy - wy * qz))
    _s1(out, 8, 0.5 * (wy * qw - wz * qx + wx * qz))
    _s1(out, 9, 0.5 * (wz * qw + wy * qx - wx * qy))


@nb.njit(cache=True)
def _deriv_jac4(z, u, fx, fu):
    """fx (10, 10, LW), fu (10, 4, LW): the structural entries (zeros elsewhere)."""
    qw, qx, qy, qz = _g1(z, 6), _g1(z, 7), _g1(z, 8), _g1(z, 9)
    c, wx, wy, wz = _g1(u, 0), _g1(u, 1), _g1(u, 2), _g1(u, 3)
    c2 = 2.0 * c
    _s2(fx, 3, 6, c2 * qy)
    _s2(fx, 3, 7, c2 * qz)
    _s2(fx, 3, 8, c2 * qw)
    _s2(fx, 3, 9, c2 * qx)
    _s2(fx, 4, 6, -c2 * qx)
    _s2(fx, 4, 7, -c2 * qw)
    _s2(fx, 4, 8, c2 * qz)
    _s2(fx, 4, 9, c2 * qy)
    _s2(fx, 5, 6, c2 * qw)
    _s2(fx, 5, 7, -c2 * qx)
    _s2(fx, 5, 8, -c2 * qy)
    _s2(fx, 5, 9, c2 * qz)
    _s2(fu, 3, 0, 2.0 * (qw * qy + qx * qz))
    _s2(fu, 4, 0, 2.0 * (qy * qz - qw * qx))
    _s2(fu, 5, 0, qw * qw - qx * qx - qy * qy + qz * qz)
    h = 0.5
    _s2(fx, 6, 7, -h * wx)
    _s2(fx, 6, 8, -h * wy)
    _s2(fx, 6, 9, -h * wz)
    _s2(fx, 7, 6, h * wx)
    _s2(fx, 7, 8, h * wz)
    _s2(fx, 7, 9, -h * wy)
    _s2(fx, 8, 6, h * wy)
    _s2(fx, 8, 7, -h * wz)
    _s2(fx, 8, 9, h * wx)
    _s2(fx, 9, 6, h * wz)
    _s2(fx, 9, 7, h * wy)
    _s2(fx, 9, 8, -h * wx)
    _s2(fu, 6, 1, -h * qx)
    _s2(fu, 6, 2, -h * qy)
    _s2(fu, 6, 3, -h * qz)
    _s2(fu, 7, 1, h * qw)
    _s2(fu, 7, 2, -h * qz)
    _s2(fu, 7, 3, h * qy)
    _s2(fu, 8, 1, h * qz)
    _s2(fu, 8, 2, h * qw)
    _s2(fu, 8, 3, -h * qx)
    _s2(fu, 9, 1, -h * qy)
    _s2(fu, 9, 2, h * qx)
    _s2(fu, 9, 3, h * qw)


@nb.njit(cache=True)
def _rk4_4(x, u, a_ext, dt, out, k1, k2, k3, k4, tmp):
    _deriv4(x, u, a_ext, k1)
    for i in range(NX):
        _s1(tmp, i, _g1(x, i) + 0.5 * dt * _g1(k1, i))
    _deriv4(tmp, u, a_ext, k2)
    for i in range(NX):
        _s1(tmp, i, _g1(x, i) + 0.5 * dt * _g1(k2, i))
    _deriv4(tmp, u, a_ext, k3)
    for i in range(NX):
        _s1(tmp, i, _g1(x, i) + dt * _g1(k3, i))
    _deriv4(tmp, u, a_ext, k4)
    for i in range(NX):
        _s1(out, i, _g1(x, i) + dt / 6.0 * (_g1(k1, i) + 2.0 * _g1(k2, i) + 2.0 * _g1(k3, i) + _g1(k4, i)))


@nb.njit(cache=True)
def _rk4_jac4(x, u, a_ext, dt, A, B, fx, fu, kk, z, dz, kd, acc_j):
    """:func:`hympc_env.fast_mpc._rk4_jac_ws` on 4 lanes: A (10, 10, LW), B (10, 4, LW)."""
    one = vsplat(1.0)
    zero = vsplat(0.0)
    for i in range(NX):
        _s1(z, i, _g1(x, i))
        for j in range(6, NZ):
            _s2(dz, i, j, one if i == j else zero)
            _s2(acc_j, i, j, zero)
    weights = (1.0, 2.0, 2.0, 1.0)
    steps = (0.5, 0.5, 1.0, 0.0)
    velocity_weight = 0.0
    for s in range(4):
        _deriv4(z, u, a_ext, kk)
        _deriv_jac4(z, u, fx, fu)
        for j in range(6, NZ):
            for i in range(3):
                _s2(kd, i, j, _g2(dz, 3 + i, j))
            d6, d7, d8, d9 = _g2(dz, 6, j), _g2(dz, 7, j), _g2(dz, 8, j), _g2(dz, 9, j)
            for i in range(3, NX):
                _s2(
                    kd, i, j,
                    _g2(fx, i, 6) * d6 + _g2(fx, i, 7) * d7 + _g2(fx, i, 8) * d8 + _g2(fx, i, 9) * d9,
                )  # fmt: skip
        for i in range(3, NX):
            for j in range(NU):
                _s2(kd, i, NX + j, _g2(kd, i, NX + j) + _g2(fu, i, j))
        w = weights[s] * dt / 6.0
        a = steps[s] * dt
        velocity_weight += w * 1.0
        for i in range(NX):
            for j in range(6, NZ):
                k_ij = _g2(kd, i, j)
                _s2(acc_j, i, j, _g2(acc_j, i, j) + w * k_ij)
                _s2(dz, i, j, (one if i == j else zero) + a * k_ij)
            _s1(z, i, _g1(x, i) + a * _g1(kk, i))
    for i in range(NX):
        for j in range(6):
            _s2(A, i, j, one if i == j else zero)
        for j in range(6, NX):
            _s2(A, i, j, (one if i == j else zero) + _g2(acc_j, i, j))
        for j in range(NU):
            _s2(B, i, j, _g2(acc_j, i, NX + j))
    vw = vsplat(0.0 + velocity_weight)
    for m in range(3):
        _s2(A, m, 3 + m, vw)


@nb.njit(cache=True)
def _rollout4(x0, U, a_ext, dt, X, rk):
    k1, k2, k3, k4, tmp = rk
    for i in range(NX):
        _s2(X, 0, i, _g1(x0, i))
    for k in range(U.shape[0]):
        _rk4_4(X[k], U[k], a_ext, dt, X[k + 1], k1, k2, k3, k4, tmp)


@nb.njit(cache=True)
def _cost4(X, U, ref, W, xt, wt, qu, uh, out):
    """:func:`hympc_env.fast_mpc._cost` of the 4 lanes into ``out`` (LW,)."""
    total = vsplat(0.0)
    horizon = U.shape[0]
    for k in range(horizon):
        for i in range(NU):
            d = _g2(U, k, i) - uh[i]
            total = total + qu[i] * d * d
        for i in range(NX):
            d = _g2(X, k + 1, i) - _g2(ref, k, i)
            total = total + _g2(W, k, i) * d * d
    for i in range(NX):
        d = _g2(X, horizon, i) - _g1(xt, i)
        total = total + _g1(wt, i) * d * d
    vstore(out, 0, total)


# --- the backward pass's products on 4 lanes: fast_mpc's _mul_MA, _mul_AtM, _vec_times, ... ------
@nb.njit(cache=True)
def _mul_MA4(M, A, dt, out):
    for i in range(NX):
        for j in range(3):
            m_ij = _g2(M, i, j)
            _s2(out, i, j, m_ij)
            _s2(out, i, 3 + j, dt * m_ij + _g2(M, i, 3 + j))
        a6 = vsplat(0.0)
        a7 = vsplat(0.0)
        a8 = vsplat(0.0)
        a9 = vsplat(0.0)
        for m in range(NX):
            mim = _g2(M, i, m)
            a6 = a6 + mim * _g2(A, m, 6)
            a7 = a7 + mim * _g2(A, m, 7)
            a8 = a8 + mim * _g2(A, m, 8)
            a9 = a9 + mim * _g2(A, m, 9)
        _s2(out, i, 6, a6)
        _s2(out, i, 7, a7)
        _s2(out, i, 8, a8)
        _s2(out, i, 9, a9)


@nb.njit(cache=True)
def _mul_AtM4(A, M, dt, out):
    for j in range(NX):
        for i in range(3):
            m_ij = _g2(M, i, j)
            _s2(out, i, j, m_ij)
            _s2(out, 3 + i, j, dt * m_ij + _g2(M, 3 + i, j))
        a6 = vsplat(0.0)
        a7 = vsplat(0.0)
        a8 = vsplat(0.0)
        a9 = vsplat(0.0)
        for m in range(NX):
            mmj = _g2(M, m, j)
            a6 = a6 + _g2(A, m, 6) * mmj
            a7 = a7 + _g2(A, m, 7) * mmj
            a8 = a8 + _g2(A, m, 8) * mmj
            a9 = a9 + _g2(A, m, 9) * mmj
        _s2(out, 6, j, a6)
        _s2(out, 7, j, a7)
        _s2(out, 8, j, a8)
        _s2(out, 9, j, a9)


@nb.njit(cache=True)
def _stage_products4(Ak, Bk, Vx, Vxx, Uk, qu, uh, mu, dt, VA, VB, Qxx, Qx, Qu, Quu, Qux):
    """Qxx, Qx, Qu, Quu (with the regularisation ``mu`` (LW,)), Qux of one stage, as
    ``_solve_one`` forms them (each sum in the scalar kernel's order)."""
    _mul_MA4(Vxx, Ak, dt, VA)
    _mul_AtM4(Ak, VA, dt, Qxx)
    for i in range(NX):  # _vec_times(Ak, Vx, Qx)
        acc = vsplat(0.0)
        for m in range(NX):
            acc = acc + _g2(Ak, m, i) * _g1(Vx, m)
        _s1(Qx, i, acc)
    for i in range(NX):  # _row_times4(Vxx, i, Bk, VB, i)
        b0 = vsplat(0.0)
        b1 = vsplat(0.0)
        b2 = vsplat(0.0)
        b3 = vsplat(0.0)
        for m in range(NX):
            v = _g2(Vxx, i, m)
            b0 = b0 + v * _g2(Bk, m, 0)
            b1 = b1 + v * _g2(Bk, m, 1)
            b2 = b2 + v * _g2(Bk, m, 2)
            b3 = b3 + v * _g2(Bk, m, 3)
        _s2(VB, i, 0, b0)
        _s2(VB, i, 1, b1)
        _s2(VB, i, 2, b2)
        _s2(VB, i, 3, b3)
    for i in range(NU):
        acc = 2.0 * qu[i] * (_g1(Uk, i) - uh[i])
        for m in range(NX):
            acc = acc + _g2(Bk, m, i) * _g1(Vx, m)
        _s1(Qu, i, acc)
    mu4 = vload(mu, 0)
    for i in range(NU):
        for j in range(NU):  # _col_times(Bk, i, VB, Quu, i)
            acc = vsplat(0.0)
            for m in range(NX):
                acc = acc + _g2(Bk, m, i) * _g2(VB, m, j)
            _s2(Quu, i, j, acc)
        _s2(Quu, i, i, _g2(Quu, i, i) + (2.0 * qu[i] + mu4))
        for j in range(NX):  # _col_times(Bk, i, VA, Qux, i)
            acc = vsplat(0.0)
            for m in range(NX):
                acc = acc + _g2(Bk, m, i) * _g2(VA, m, j)
            _s2(Qux, i, j, acc)


@nb.njit(cache=True)
def _value_update4(Kk, du, Qx, Qu, Quu, Qux, Qxx, quu_du, quu_K, Vx, Vxx, ok):
    """Vx, Vxx of ``_solve_one``'s value update, written only on the lanes ``ok``."""
    m = vmask(ok, 0)
    for a in range(NU):
        acc = _g1(Qu, a)
        for b in range(NU):
            acc = acc + _g2(Quu, a, b) * _g1(du, b)
        _s1(quu_du, a, acc)
        for j in range(NX):
            acc = _g2(Qux, a, j)
            for b in range(NU):
                acc = acc + _g2(Quu, a, b) * _g2(Kk, b, j)
            _s2(quu_K, a, j, acc)
    for i in range(NX):
        acc = _g1(Qx, i)
        for a in range(NU):
            acc = acc + (_g2(Kk, a, i) * _g1(quu_du, a) + _g2(Qux, a, i) * _g1(du, a))
        _s1(Vx, i, vselect(m, acc, _g1(Vx, i)))
    for i in range(NX):
        for j in range(i, NX):
            acc = _g2(Qxx, i, j)
            for a in range(NU):
                acc = acc + (_g2(Kk, a, i) * _g2(quu_K, a, j) + _g2(Qux, a, i) * _g2(Kk, a, j))
            new = vselect(m, acc, _g2(Vxx, i, j))
            _s2(Vxx, i, j, new)
            _s2(Vxx, j, i, new)


# --- the stage's box QP and feedback gains on 4 lanes: fast_mpc's _box_qp_ws, _chol_solve_ws ------
@nb.njit(cache=True)
def _chol4(H, free, rhs, out, Lc, y):
    """:func:`hympc_env.fast_mpc._chol_solve_ws` on 4 lanes: H (4, 4, LW), free (4, LW), rhs and
    out (4, m, LW). Returns the mask of the lanes whose free block is positive definite (the
    scalar ``True``); ``out`` is written on every lane (meaningless where the mask is off)."""
    one = vsplat(1.0)
    zero = vsplat(0.0)
    good = msplat(True)
    for i in range(NU):
        free_i = vmask(free, i * LW)
        for j in range(i + 1):
            s = vselect(mand(free_i, vmask(free, j * LW)), _g2(H, i, j), one if i == j else zero)
            for m in range(j):
                s = s - _g2(Lc, i, m) * _g2(Lc, j, m)
            if i == j:
                good = mand(good, mnot(s <= 1e-12))
                _s2(Lc, i, i, vsqrt(s))
            else:
                _s2(Lc, i, j, s / _g2(Lc, j, j))
    for col in range(rhs.shape[1]):
        for i in range(NU):
            s = vselect(vmask(free, i * LW), _g2(rhs, i, col), zero)
            for m in range(i):
                s = s - _g2(Lc, i, m) * _g1(y, m)
            _s1(y, i, s / _g2(Lc, i, i))
        for i in range(NU - 1, -1, -1):
            s = _g1(y, i)
            for m in range(i + 1, NU):
                s = s - _g2(Lc, m, i) * _g2(out, m, col)
            _s2(out, i, col, s / _g2(Lc, i, i))
    return good


@nb.njit(cache=True)
def _qp_value4(q, H, x):
    value = vsplat(0.0)
    for i in range(NU):
        xi = _g1(x, i)
        value = value + _g1(q, i) * xi
        for j in range(NU):
            value = value + 0.5 * xi * _g2(H, i, j) * _g1(x, j)
    return value


@nb.njit(cache=True)
def _box_qp4(H, q, lower, upper, x0, x, free, active, grad, step, rhs, trial, chosen, Lc, y):
    """:func:`hympc_env.fast_mpc._box_qp_ws` (projected Newton on a 4-input box QP) on the lanes
    ``active``: each lane runs the scalar iterations, line searches and exits. Returns the mask
    of the lanes where it succeeds (off where a Cholesky failed: the scalar ``return False``)."""
    for i in range(NU):
        _s1(x, i, vmin(vmax(_g1(x0, i), _g1(lower, i)), _g1(upper, i)))
    ok = msplat(True)
    running = active
    for _ in range(30):
        if not many(running):
            break
        for i in range(NU):
            acc = _g1(q, i)
            for j in range(NU):
                acc = acc + _g2(H, i, j) * _g1(x, j)
            _s1(grad, i, acc)
        some_free = msplat(False)
        gnorm = vsplat(0.0)
        for i in range(NU):
            xi = _g1(x, i)
            gi = _g1(grad, i)
            clamped = mor(
                mand(xi <= _g1(lower, i) + 1e-12, gi > 0.0), mand(xi >= _g1(upper, i) - 1e-12, gi < 0.0)
            )
            free_i = mnot(clamped)
            mstore(free, i * LW, free_i)
            some_free = mor(some_free, free_i)
            gnorm = vselect(free_i, vmax(gnorm, vabs(gi)), gnorm)
            _s2(rhs, i, 0, -gi)
        running = mand(mand(running, some_free), mnot(gnorm < 1e-10))
        if not many(running):
            break
        good = _chol4(H, free, rhs, step, Lc, y)
        ok = mand(ok, mnot(mand(running, mnot(good))))
        running = mand(running, good)
        value = _qp_value4(q, H, x)
        alpha = vsplat(1.0)
        improved = msplat(False)
        searching = running
        for _ls in range(20):
            if not many(searching):
                break
            for i in range(NU):
                _s1(trial, i, vmin(vmax(_g1(x, i) + alpha * _g2(step, i, 0), _g1(lower, i)), _g1(upper, i)))
            tv = _qp_value4(q, H, trial)
            expected = vsplat(0.0)
            for i in range(NU):
                expected = expected + _g1(grad, i) * (_g1(trial, i) - _g1(x, i))
            accept = mand(searching, tv - value <= 0.1 * expected)
            for i in range(NU):
                _s1(chosen, i, vselect(accept, _g1(trial, i), _g1(chosen, i)))
            improved = mor(improved, accept)
            searching = mand(searching, mnot(accept))
            alpha = vselect(searching, alpha * 0.5, alpha)
        running = mand(running, improved)
        moved = vsplat(0.0)
        for i in range(NU):
            xi = _g1(x, i)
            ti = _g1(chosen, i)
            moved = vselect(running, vmax(moved, vabs(ti - xi)), moved)
            _s1(x, i, vselect(running, ti, xi))
        running = mand(running, mnot(moved < 1e-12))
    for i in range(NU):  # the final free set at the solution
        acc = _g1(q, i)
        for j in range(NU):
            acc = acc + _g2(H, i, j) * _g1(x, j)
        xi = _g1(x, i)
        clamped = mor(
            mand(xi <= _g1(lower, i) + 1e-12, acc > 0.0), mand(xi >= _g1(upper, i) - 1e-12, acc < 0.0)
        )
        mstore(free, i * LW, mnot(clamped))
    return ok


@nb.njit(cache=True)
def _stage_gains4(Quu, Qu, Qux, Uk, ulo, uhi, kff_k, Kfb_k, du, dv1, dv2, stage_ok, ws):
    """The stage's box QP and feedback gains, committed on the lanes ``stage_ok`` where both
    succeed (``stage_ok`` is switched off where one fails: the scalar ``break``)."""
    lower, upper, free, grad, step, rhs1, trial, chosen, Lc, y, rhs, kfb = ws
    for i in range(NU):
        u_i = _g1(Uk, i)
        _s1(lower, i, ulo[i] - u_i)
        _s1(upper, i, _g1(uhi, i) - u_i)
    active = vmask(stage_ok, 0)
    good = mand(
        active,
        _box_qp4(Quu, Qu, lower, upper, kff_k, du, free, active, grad, step, rhs1, trial, chosen, Lc, y),
    )
    if many(good):
        for i in range(NU):
            for j in range(NX):
                _s2(rhs, i, j, -_g2(Qux, i, j))
        good = mand(good, _chol4(Quu, free, rhs, kfb, Lc, y))
    mstore(stage_ok, 0, good)
    if not many(good):
        return
    zero = vsplat(0.0)
    d1 = vload(dv1, 0)
    d2 = vload(dv2, 0)
    for i in range(NU):
        du_i = _g1(du, i)
        _s1(kff_k, i, vselect(good, du_i, _g1(kff_k, i)))
        free_i = vmask(free, i * LW)
        for j in range(NX):
            _s2(Kfb_k, i, j, vselect(good, vselect(free_i, _g2(kfb, i, j), zero), _g2(Kfb_k, i, j)))
    for i in range(NU):
        du_i = _g1(du, i)
        d1 = d1 + du_i * _g1(Qu, i)
        for j in range(NU):
            d2 = d2 + 0.5 * du_i * _g2(Quu, i, j) * _g1(du, j)
    vstore(dv1, 0, vselect(good, d1, vload(dv1, 0)))
    vstore(dv2, 0, vselect(good, d2, vload(dv2, 0)))


@nb.njit(cache=True)
def _stage_scratch():
    return (
        np.empty((NU, LW)), np.empty((NU, LW)), np.zeros((NU, LW), np.bool_), np.empty((NU, LW)),
        np.zeros((NU, 1, LW)), np.zeros((NU, 1, LW)), np.zeros((NU, LW)), np.zeros((NU, LW)),
        np.zeros((NU, NU, LW)), np.zeros((NU, LW)), np.zeros((NU, NX, LW)), np.zeros((NU, NX, LW)),
    )  # fmt: skip


# --- one block: ``_solve_problem`` for every problem of a queue, lanes refilled ----------------------
@nb.njit(cache=True)
def _load(b, p, x0s, refs, Ws, xts, wts, uhis, a_exts, U_in, x0, ref, W, xt, wt, uhi, a_ext, U):
    horizon = ref.shape[0]
    for i in range(NX):
        x0[i, p] = x0s[b, i]
        xt[i, p] = xts[b, i]
        wt[i, p] = wts[b, i]
    for i in range(NU):
        uhi[i, p] = uhis[b, i]
    for i in range(3):
        a_ext[i, p] = a_exts[b, i]
    for k in range(horizon):
        for i in range(NX):
            ref[k, i, p] = refs[b, k, i]
            W[k, i, p] = Ws[b, k, i]
        for i in range(NU):
            U[k, i, p] = U_in[b, k, i]


@nb.njit(cache=True)
def _store(b, p, U, X, U_out, X_out):
    for k in range(U.shape[0]):
        for i in range(NU):
            U_out[b, k, i] = U[k, i, p]
    for k in range(X.shape[0]):
        for i in range(NX):
            X_out[b, k, i] = X[k, i, p]


@nb.njit(cache=True)
def _next(queues, heads, r):
    """The next problem of row ``r`` of ``queues``, -1 when it has none left (a look: the
    head does not move; another thread may take it first)."""
    head = fetch_add(heads, r, 0)
    return queues[r, head] if head < queues.shape[1] else -1


@nb.njit(cache=True)
def _take(queues, heads, r):
    """Take the next problem of row ``r`` of ``queues`` (its head moves atomically, so that
    threads sharing ``heads`` take every problem once): ``(problem, position)``, problem -1
    when the row has none left."""
    head = fetch_add(heads, r, 1)
    if head < queues.shape[1]:
        return queues[r, head], head
    return -1, head


@nb.njit(cache=True)
def _any(flags):
    for p in range(flags.shape[0]):
        if flags[p]:
            return True
    return False


@nb.njit(cache=True)
def _solve_queue(queues, heads, x0s, refs, Ws, xts, wts, qu, uh, ulo, uhis, a_exts, dt, U_io, X_out,
                 max_iter, tol, costs, iters, conv, pool, options):  # fmt: skip
    """Solve the problems of ``queues`` (indices into the batch, ``-1``-padded rows) on one
    block of LW lanes; ``heads`` (one int64 per row) is where each row's next problem is, and
    the other arguments are :func:`hympc_env.fast_mpc._solve_problem`'s.

    One row: the lanes take its problems in turn as they free up (the step's problems); blocks
    on other threads that share ``heads`` take from the same row, so that no thread waits
    for another's share. LW rows: lane ``p`` solves row ``p`` in order as a chain, each
    problem also trying its predecessor's solution when that one converged
    (:func:`hympc_env.fast_mpc._solve_chain`, the planning API's candidates)."""
    horizon = refs.shape[1]
    x0 = np.zeros((NX, LW))
    ref = np.zeros((horizon, NX, LW))
    W = np.zeros((horizon, NX, LW))
    xt = np.zeros((NX, LW))
    wt = np.zeros((NX, LW))
    uhi = np.zeros((NU, LW))
    a_ext = np.zeros((3, LW))
    U = np.zeros((horizon, NU, LW))
    X = np.zeros((horizon + 1, NX, LW))
    rk = (np.empty((NX, LW)), np.empty((NX, LW)), np.empty((NX, LW)), np.empty((NX, LW)), np.empty((NX, LW)))
    fx = np.zeros((NX, NX, LW))
    fu = np.zeros((NX, NU, LW))
    kk = np.empty((NX, LW))
    zs = np.empty((NX, LW))
    dz = np.empty((NX, NZ, LW))
    kd = np.empty((NX, NZ, LW))
    acc_j = np.empty((NX, NZ, LW))
    A = np.empty((horizon, NX, NX, LW))
    B = np.empty((horizon, NX, NU, LW))
    kff = np.zeros((horizon, NU, LW))
    Kfb = np.zeros((horizon, NU, NX, LW))
    Xn = np.zeros((horizon + 1, NX, LW))
    Un = np.zeros((horizon, NU, LW))
    Ug = np.zeros((horizon, NU, LW))
    Vx = np.empty((NX, LW))
    Vxx = np.empty((NX, NX, LW))
    VA = np.empty((NX, NX, LW))
    VB = np.empty((NX, NU, LW))
    Qx = np.empty((NX, LW))
    Qu = np.empty((NU, LW))
    Qxx = np.empty((NX, NX, LW))
    Quu = np.empty((NU, NU, LW))
    Qux = np.empty((NU, NX, LW))
    du = np.zeros((NU, LW))
    quu_du = np.empty((NU, LW))
    quu_K = np.empty((NU, NX, LW))
    sc = _stage_scratch()
    J = np.zeros(LW)
    Jn = np.zeros(LW)
    cost = np.zeros(LW)
    best = np.zeros(LW)
    mu = np.zeros(LW)
    dv1 = np.zeros(LW)
    dv2 = np.zeros(LW)
    alpha = np.ones(LW)
    it_count = np.zeros(LW, np.int64)
    lane_of = np.full(LW, -1, np.int64)  # the problem in each lane, -1: none
    busy = np.zeros(LW, np.bool_)
    fresh = np.zeros(LW, np.bool_)
    pending = np.zeros(LW, np.bool_)
    stage_ok = np.zeros(LW, np.bool_)
    backward_ok = np.zeros(LW, np.bool_)
    accepted = np.zeros(LW, np.bool_)
    searching = np.zeros(LW, np.bool_)
    has_option = np.zeros(LW, np.bool_)
    pick = np.full(LW, -1, np.int64)
    prev_of = np.full(LW, -1, np.int64)  # a chained lane's predecessor, -1: none
    from_prev = np.zeros(LW, np.bool_)
    n_opt = options.shape[1]
    chained = queues.shape[0] > 1
    while True:
        # 1. refill empty lanes: ``_solve_problem``'s choice of a start, ``_solve_one``'s first roll-out
        for p in range(LW):
            fresh[p] = False
            r = p if chained else 0
            if not busy[p] and _next(queues, heads, r) >= 0:
                b, position = _take(queues, heads, r)
                if b < 0:  # another block took it
                    continue
                prev_of[p] = queues[r, position - 1] if chained and position > 0 else -1
                _load(b, p, x0s, refs, Ws, xts, wts, uhis, a_exts, U_io, x0, ref, W, xt, wt, uhi, a_ext, U)
                lane_of[p] = b
                fresh[p] = True
                from_prev[p] = False
        if _any(fresh):  # (busy lanes keep X: the roll-outs of the fresh lanes go to Xn)
            _rollout4(x0, U, a_ext, dt, Xn, rk)
            _cost4(Xn, U, ref, W, xt, wt, qu, uh, best)
            for p in range(LW):
                if fresh[p]:
                    if not np.isfinite(best[p]):
                        best[p] = np.inf
                    pick[p] = -1
            for o in range(n_opt):
                for p in range(LW):
                    has_option[p] = fresh[p] and options[lane_of[p], o] >= 0
                if not _any(has_option):
                    continue
                for p in range(LW):
                    idx = options[lane_of[p], o] if has_option[p] else -1
                    for k in range(horizon):
                        for i in range(NU):
                            Ug[k, i, p] = pool[idx, k, i] if idx >= 0 else uh[i]
                _rollout4(x0, Ug, a_ext, dt, Xn, rk)
                _cost4(Xn, Ug, ref, W, xt, wt, qu, uh, cost)
                for p in range(LW):
                    if has_option[p] and cost[p] < best[p]:
                        best[p] = cost[p]
                        pick[p] = options[lane_of[p], o]
            if chained:  # ``_solve_chain``: the predecessor's solution, when it converged
                for p in range(LW):
                    has_option[p] = fresh[p] and prev_of[p] >= 0 and conv[prev_of[p]]
                if _any(has_option):
                    for p in range(LW):
                        for k in range(horizon):
                            for i in range(NU):
                                Ug[k, i, p] = U_io[prev_of[p], k, i] if has_option[p] else uh[i]
                    _rollout4(x0, Ug, a_ext, dt, Xn, rk)
                    _cost4(Xn, Ug, ref, W, xt, wt, qu, uh, cost)
                    for p in range(LW):
                        if has_option[p] and cost[p] < best[p]:
                            best[p] = cost[p]
                            from_prev[p] = True
            for p in range(LW):
                if fresh[p]:
                    if from_prev[p]:
                        for k in range(horizon):
                            for i in range(NU):
                                U[k, i, p] = U_io[prev_of[p], k, i]
                    elif pick[p] >= 0:
                        for k in range(horizon):
                            for i in range(NU):
                                U[k, i, p] = pool[pick[p], k, i]
                    for k in range(horizon):
                        for i in range(NU):
                            U[k, i, p] = min(max(U[k, i, p], ulo[i]), uhi[i, p])
            _rollout4(x0, U, a_ext, dt, Xn, rk)
            _cost4(Xn, U, ref, W, xt, wt, qu, uh, cost)
            for p in range(LW):
                if not fresh[p]:
                    continue
                for k in range(horizon + 1):
                    for i in range(NX):
                        X[k, i, p] = Xn[k, i, p]
                J[p] = cost[p]
                mu[p] = 1e-6
                it_count[p] = 0
                for k in range(horizon):  # ``_solve_one``'s zero gains
                    for i in range(NU):
                        kff[k, i, p] = 0.0
                        for j in range(NX):
                            Kfb[k, i, j, p] = 0.0
                if np.isfinite(J[p]) and max_iter > 0:
                    busy[p] = True
                else:  # not finite: (J, 0, False); or no iteration allowed
                    b = lane_of[p]
                    costs[b], iters[b], conv[b] = J[p], 0, False
                    _store(b, p, U, X, U_io, X_out)
                    lane_of[p] = -1
            refill = False
            for p in range(LW):
                refill = refill or (not busy[p] and _next(queues, heads, p if chained else 0) >= 0)
            if refill:
                continue  # fill the lanes that ended at once
        if not _any(busy):
            break
        for p in range(LW):
            if busy[p]:
                it_count[p] += 1
        # 2. the Jacobians of the horizon, then the backward pass with regularisation retries
        for k in range(horizon):
            _rk4_jac4(X[k], U[k], a_ext, dt, A[k], B[k], fx, fu, kk, zs, dz, kd, acc_j)
        for p in range(LW):
            pending[p] = busy[p]
            backward_ok[p] = False
        for _attempt in range(12):
            if not _any(pending):
                break
            for i in range(NX):
                diff = _g2(X, horizon, i)
                w_last = _g2(W, horizon - 1, i)
                wt_i = _g1(wt, i)
                _s1(
                    Vx, i, 2.0 * w_last * (diff - _g2(ref, horizon - 1, i)) + 2.0 * wt_i * (diff - _g1(xt, i))
                )
                for j in range(NX):
                    _s2(Vxx, i, j, vsplat(0.0))
                _s2(Vxx, i, i, 2.0 * (w_last + wt_i))
            for p in range(LW):
                if pending[p]:
                    dv1[p] = 0.0
                    dv2[p] = 0.0
                stage_ok[p] = pending[p]
            for k in range(horizon - 1, -1, -1):
                if not _any(stage_ok):
                    break
                _stage_products4(A[k], B[k], Vx, Vxx, U[k], qu, uh, mu, dt, VA, VB, Qxx, Qx, Qu, Quu, Qux)
                _stage_gains4(Quu, Qu, Qux, U[k], ulo, uhi, kff[k], Kfb[k], du, dv1, dv2, stage_ok, sc)
                _value_update4(Kfb[k], du, Qx, Qu, Quu, Qux, Qxx, quu_du, quu_K, Vx, Vxx, stage_ok)
                if k >= 1:
                    m = vmask(stage_ok, 0)
                    for i in range(NX):
                        w_prev = _g2(W, k - 1, i)
                        vx = _g1(Vx, i) + 2.0 * w_prev * (_g2(X, k, i) - _g2(ref, k - 1, i))
                        _s1(Vx, i, vselect(m, vx, _g1(Vx, i)))
                        vxx = _g2(Vxx, i, i) + 2.0 * w_prev
                        _s2(Vxx, i, i, vselect(m, vxx, _g2(Vxx, i, i)))
            for p in range(LW):
                if not pending[p]:
                    continue
                if stage_ok[p]:
                    backward_ok[p] = True
                    pending[p] = False
                else:
                    mu[p] = max(mu[p] * 10.0, 1e-4)
        # a problem whose backward pass failed 12 times stops (the scalar ``break``)
        for p in range(LW):
            searching[p] = busy[p] and backward_ok[p]
            accepted[p] = False
            alpha[p] = 1.0
            Jn[p] = J[p]
        # 3. the forward pass with a backtracking line search
        for _ls in range(10):
            if not _any(searching):
                break
            a4 = vload(alpha, 0)
            for i in range(NX):
                _s2(Xn, 0, i, _g1(x0, i))
            for k in range(horizon):
                f0 = _g2(U, k, 0) + a4 * _g2(kff, k, 0)
                f1 = _g2(U, k, 1) + a4 * _g2(kff, k, 1)
                f2 = _g2(U, k, 2) + a4 * _g2(kff, k, 2)
                f3 = _g2(U, k, 3) + a4 * _g2(kff, k, 3)
                for j in range(NX):
                    dx = _g2(Xn, k, j) - _g2(X, k, j)
                    f0 = f0 + _g3(Kfb, k, 0, j) * dx
                    f1 = f1 + _g3(Kfb, k, 1, j) * dx
                    f2 = f2 + _g3(Kfb, k, 2, j) * dx
                    f3 = f3 + _g3(Kfb, k, 3, j) * dx
                _s2(Un, k, 0, vmin(vmax(f0, vsplat(ulo[0])), _g1(uhi, 0)))
                _s2(Un, k, 1, vmin(vmax(f1, vsplat(ulo[1])), _g1(uhi, 1)))
                _s2(Un, k, 2, vmin(vmax(f2, vsplat(ulo[2])), _g1(uhi, 2)))
                _s2(Un, k, 3, vmin(vmax(f3, vsplat(ulo[3])), _g1(uhi, 3)))
                _rk4_4(Xn[k], Un[k], a_ext, dt, Xn[k + 1], rk[0], rk[1], rk[2], rk[3], rk[4])
            _cost4(Xn, Un, ref, W, xt, wt, qu, uh, cost)
            for p in range(LW):
                if not searching[p]:
                    continue
                Jn[p] = cost[p]
                expected = -(alpha[p] * dv1[p] + alpha[p] * alpha[p] * dv2[p])
                if np.isfinite(Jn[p]) and (J[p] - Jn[p]) > 1e-4 * max(expected, 0.0) and Jn[p] < J[p]:
                    accepted[p] = True
                    searching[p] = False
                    for k in range(horizon):
                        for i in range(NU):
                            U[k, i, p] = Un[k, i, p]
                    for k in range(horizon + 1):
                        for i in range(NX):
                            X[k, i, p] = Xn[k, i, p]
                else:
                    alpha[p] *= 0.5
        # 4. the end of the iteration: lanes whose problem ends are written back
        for p in range(LW):
            if not busy[p]:
                continue
            done = False
            converged = False
            if not backward_ok[p]:
                done = True
            elif accepted[p]:
                improvement = J[p] - Jn[p]
                J[p] = Jn[p]
                mu[p] = max(mu[p] / 10.0, 1e-9)
                if improvement <= tol * max(J[p], 1e-9):
                    done = True
                    converged = True
            else:
                if -dv1[p] <= tol * max(J[p], 1e-9):
                    done = True
                    converged = True
                else:
                    mu[p] = max(mu[p] * 10.0, 1e-4)
                    if mu[p] > 1e8:
                        done = True
            if not done and it_count[p] >= max_iter:
                done = True
            if done:
                b = lane_of[p]
                costs[b], iters[b], conv[b] = J[p], it_count[p], converged
                _store(b, p, U, X, U_io, X_out)
                lane_of[p] = -1
                busy[p] = False


@nb.njit(cache=True, parallel=True)
def _solve_blocks_parallel(args, blocks):
    """:func:`_solve_queue` on ``blocks`` blocks in threads, all taking from one queue of
    every problem: a lane that frees up takes the next problem not yet taken by any block, so
    a thread that another process holds off the cores delays only the problems it has."""
    queue = np.arange(args[0].shape[0]).reshape(1, -1)
    heads = np.zeros(1, np.int64)
    for _ in nb.prange(blocks):
        _solve_queue(queue, heads, *args)


@nb.njit(cache=True)
def _solve_blocks_serial(args):
    """:func:`_solve_queue` over every problem in one block."""
    _solve_queue(np.arange(args[0].shape[0]).reshape(1, -1), np.zeros(1, np.int64), *args)


@nb.njit(cache=True, parallel=True)
def _solve_chains_parallel(args, chains, workers):
    """Chains in lanes: ``chains`` (blocks, LW, Q) of problem indices, ``-1``-padded, lane
    ``p`` of block ``i`` solving chain ``chains[i, p]`` in order; ``workers`` threads take the
    blocks one after the other from a shared counter (none waits for another's share)."""
    taken = np.zeros(1, np.int64)
    for _ in nb.prange(workers):
        while True:
            blk = fetch_add(taken, 0, 1)
            if blk >= chains.shape[0]:
                break
            _solve_queue(chains[blk], np.zeros(LW, np.int64), *args)


@nb.njit(cache=True)
def _solve_chains_serial(args, chains):
    """:func:`_solve_chains_parallel` on one thread."""
    for blk in range(chains.shape[0]):
        _solve_queue(chains[blk], np.zeros(LW, np.int64), *args)


def chain_blocks(order: np.ndarray, n_chains: int) -> np.ndarray:
    """``order`` split into ``n_chains`` consecutive chains as :func:`hympc_env.fast_mpc.solve_batch`
    splits it, laid out as (blocks, LW, Q) for :func:`_solve_chains_parallel` (``-1``-padded)."""
    n = order.shape[0]
    per_chain = -(-n // n_chains)
    blocks = -(-n_chains // LW)
    out = np.full((blocks, LW, per_chain), -1, dtype=np.int64)
    for c in range(n_chains):
        part = order[c * per_chain : min(n, (c + 1) * per_chain)]
        out[c // LW, c % LW, : part.size] = part
    return out


KERNELS = (_solve_blocks_serial, _solve_blocks_parallel, _solve_chains_serial, _solve_chains_parallel)
"""The kernels called from Python (:func:`hympc_env.kernel_cache.ensure_compiled`)."""


def warm_up() -> None:
    """Compile every kernel of :data:`KERNELS`: the serial ones by running them once on two
    blocks of tiny problems (:func:`hympc_env.fast_mpc.solve_tiny`), the parallel ones for the
    same argument types without running them (no thread pool before a fork)."""
    fast_mpc.solve_tiny(2 * LW, "lanes")
    compile_like(_solve_blocks_parallel, (*_solve_blocks_serial.signatures[0], types.int64))
    compile_like(_solve_chains_parallel, (*_solve_chains_serial.signatures[0], types.int64))
